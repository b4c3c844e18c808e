"""A Monte-Carlo sweep fanned out to a Dask cluster: packet-loss probability x seeds for the
proposed law over a Bernoulli channel, then the same sweep locally to show the records agree.

    python examples/python/distributed_sweep.py                       # a 2-worker LocalCluster
    python examples/python/distributed_sweep.py --address tcp://HOST:8786   # an existing cluster
    python examples/python/distributed_sweep.py --ray                 # Ray instead of Dask

Needs ``pip install "dask[distributed]"`` (or ``ray``).
"""
# %% Setup
from __future__ import annotations

import argparse
import statistics
import time

import etcoop


def main() -> None:
    """Run the sweep (a function, so that Dask's worker processes can import this file)."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--address", help="a Dask scheduler address (default: a LocalCluster)")
    parser.add_argument("--ray", action="store_true", help="use Ray (ray.init()) instead of Dask")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--duration", type=float, default=6.28, help="run length, s")
    args, _ = parser.parse_known_args()

    scenario = etcoop.load("paper", set={"network": {"kind": "bernoulli"}, "duration": args.duration})
    params = {"network.loss_prob": [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]}

    # %% On the cluster
    t0 = time.perf_counter()
    if args.ray:
        import ray

        ray.init(num_cpus=2, include_dashboard=False)
        records = etcoop.sweep(scenario, params=params, seeds=args.seeds, client="ray")
        ray.shutdown()
    else:
        from dask.distributed import Client, LocalCluster

        if args.address:
            client = Client(args.address, timeout="10s")  # OSError if no scheduler answers
        else:
            client = Client(LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                         dashboard_address=None))
        with client:
            records = etcoop.sweep(scenario, params=params, seeds=args.seeds, client=client)
    t_cluster = time.perf_counter() - t0

    # %% Locally (rayon threads), for comparison
    t0 = time.perf_counter()
    local = etcoop.sweep(scenario, params=params, seeds=args.seeds)
    t_local = time.perf_counter() - t0
    assert records == local, "the records depend on the engine"
    print(f"{len(records)} runs: cluster {t_cluster:.1f} s (with start-up), local {t_local:.1f} s; records identical")

    # %% Per loss probability: fraction diverged, mean max error and transmissions
    for p in params["network.loss_prob"]:
        runs = [r for r in records if r["params"]["network.loss_prob"] == p]
        ok = [r for r in runs if not r["diverged"]]
        err = [max(r["metrics"]["max_error_after_window"][:2]) for r in ok]
        tx = [r["communication"]["transmissions"] for r in ok]
        print(
            f"p = {p:.1f}: diverged {len(runs) - len(ok)}/{len(runs)}"
            + (f", max position error {statistics.mean(err) * 1e3:.3f} mm, N = {statistics.mean(tx):.0f}" if ok else "")
        )


if __name__ == "__main__":
    main()
