"""Measure the Python package's overheads (the figures of docs/python.md).

    python crates/etcoop-py/bench/overhead.py --cli target/release/etcoop [--runs 1000]

1. `etcoop.run("paper")` (the whole call: load, run, trace → numpy, summary → dict) against the
   CLI's in-process run time (`wall_time_s` of `etcoop run paper`), interleaved, medians;
2. the cost of a Python controller callback (thread CPU time): `paper-passive` at dt = 1 ms with a Python
   controller returning zeros against the built-in zero controller (same physics, same bits);
   and the object PD of examples/python/custom_controller.py per call;
3. a sweep of `--runs` runs (Bernoulli loss 0..0.45 x seeds): locally on rayon, on a
   LocalCluster(n_workers=2, processes=True), and with the CLI (`etcoop sweep --jobs 2`);
   records checked identical.
Ratios are measured in one run (the machine is shared and noisy).
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import etcoop

class ZeroController:
    name = "none"

    def update(self, m, r):
        return np.zeros(6)


def main() -> None:
    """Everything (a function: Dask's worker processes import this file)."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True, help="a release build of the etcoop CLI")
    ap.add_argument("--reps", type=int, default=21)
    ap.add_argument("--runs", type=int, default=1000, help="sweep size (multiple of 10)")
    ap.add_argument("--cb-reps", type=int, default=101, help="runs per callback-cost variant")
    ap.add_argument("--skip-sweep", action="store_true")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp())
    med = statistics.median


    def section(title):
        print(f"\n== {title}", flush=True)


    # 1. run("paper") vs the CLI's in-process time ------------------------------------------------
    section("etcoop.run('paper') vs `etcoop run paper` (wall_time_s, the loop in process)")
    etcoop.run("paper")  # warm up
    cli_loop, py_call, py_loop, cli_cpu, py_cpu = [], [], [], [], []
    for _ in range(args.reps):
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run([args.cli, "run", "paper", "--no-plot", "--out", str(tmp / "cli")],
                       check=True, capture_output=True)
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cli_cpu.append(c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime)
        cli_loop.append(json.loads((tmp / "cli" / "summary.json").read_text())["wall_time_s"])
        t0, u0 = time.perf_counter(), time.thread_time()
        r = etcoop.run("paper")
        py_cpu.append(time.thread_time() - u0)
        py_call.append(time.perf_counter() - t0)
        py_loop.append(r.summary["wall_time_s"])
    print(f"CLI in-process run       median {med(cli_loop) * 1e3:8.2f} ms  (min {min(cli_loop) * 1e3:.2f})")
    print(f"etcoop.run('paper') call median {med(py_call) * 1e3:8.2f} ms  (min {min(py_call) * 1e3:.2f})")
    print(f"  of which the loop      median {med(py_loop) * 1e3:8.2f} ms")
    print(f"ratio call / CLI = {med(py_call) / med(cli_loop):.3f} (medians), {min(py_call) / min(cli_loop):.3f} (minima)")
    print(f"CPU time: etcoop.run('paper') call (thread) median {med(py_cpu) * 1e3:.2f} ms (min "
          f"{min(py_cpu) * 1e3:.2f}); whole CLI process (start, load, run, trace.csv) median "
          f"{med(cli_cpu) * 1e3:.2f} ms (min {min(cli_cpu) * 1e3:.2f}); ratio "
          f"{med(py_cpu) / med(cli_cpu):.3f} (medians)")
    # The loop alone in this process (the code `etcoop run` times: the same Compiled, the same
    # Rust loop), thread CPU time, against the whole etcoop.run call, interleaved.
    loop_cpu, call_cpu = [], []
    for _ in range(args.reps):
        sim = etcoop.Simulation("paper")
        u0 = time.thread_time()
        sim.run()
        loop_cpu.append(time.thread_time() - u0)
        u0 = time.thread_time()
        etcoop.run("paper")
        call_cpu.append(time.thread_time() - u0)
    print(f"CPU time in this process: Simulation('paper').run() (the loop) median "
          f"{med(loop_cpu) * 1e3:.2f} ms (min {min(loop_cpu) * 1e3:.2f}); etcoop.run('paper') "
          f"median {med(call_cpu) * 1e3:.2f} ms (min {min(call_cpu) * 1e3:.2f}); ratio "
          f"{med(call_cpu) / med(loop_cpu):.3f} (medians), {min(call_cpu) / min(loop_cpu):.3f} (minima)")
    lines = (tmp / "cli" / "trace.csv").read_text().splitlines()
    names = lines[0].split(",")
    px = np.array([float(l.split(",")[names.index("px")]) for l in lines[1:]])
    print(f"max |trace['px'] - CLI px| = {np.max(np.abs(r.trace['px'] - px)):.3e}")

    # 2. callback cost ------------------------------------------------------------------------------
    section("Python controller callback cost")


    Zero = ZeroController


    fast = {"sample_time": 0.001, "duration": 1.0}
    a = etcoop.run("paper-passive", set=fast, wall_time=False)
    b = etcoop.run("paper-passive", set=fast, wall_time=False, controller=Zero())
    assert a.summary == b.summary, "the Python zero controller must give the built-in's run"
    calls = a.summary["communication"]["evaluations"]
    # CPU time of this thread (the Rust loop runs on it, the callbacks too): far less
    # sensitive than wall time to the other processes of a shared machine.
    t_rust, t_py = [], []
    for _ in range(args.cb_reps):
        t0 = time.thread_time()
        etcoop.run("paper-passive", set=fast)
        t_rust.append(time.thread_time() - t0)
        t0 = time.thread_time()
        etcoop.run("paper-passive", set=fast, controller=Zero())
        t_py.append(time.thread_time() - t0)
    per = (med(t_py) - med(t_rust)) / calls
    per_min = (min(t_py) - min(t_rust)) / calls
    print(f"paper-passive, dt = 1 ms, {calls} controller calls, {len(t_py)} runs each: built-in "
          f"median {med(t_rust) * 1e3:.2f} ms (min {min(t_rust) * 1e3:.2f}), Python zeros median "
          f"{med(t_py) * 1e3:.2f} ms (min {min(t_py) * 1e3:.2f}) -> {per * 1e6:.2f} µs per callback "
          f"(medians), {per_min * 1e6:.2f} µs (minima); thread CPU time")

    sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "examples" / "python"))
    sys.argv = [sys.argv[0]]
    from custom_controller import ObjectPD  # noqa: E402  (runs the example once, too)

    model = etcoop.Model("paper")
    tt = {"trigger": {"kind": "tt"}}
    t_pd, t_none = [], []
    for _ in range(max(5, args.reps // 3)):
        t0 = time.thread_time()
        etcoop.run("paper", set={**tt, "controller": {"kind": "none"}})
        t_none.append(time.thread_time() - t0)
        t0 = time.thread_time()
        r_pd = etcoop.run("paper", set=tt, controller=ObjectPD(model))
        t_pd.append(time.thread_time() - t0)
    n_pd = r_pd.summary["communication"]["evaluations"]
    print(f"object PD (numpy, 2 Model.dynamics + pinv per call), {n_pd} calls: "
          f"{(med(t_pd) - med(t_none)) / n_pd * 1e6:.1f} µs per call "
          f"(run {med(t_pd) * 1e3:.1f} ms vs built-in zero torque {med(t_none) * 1e3:.1f} ms; "
          f"thread CPU time, medians)")

    if args.skip_sweep:
        return

    # 3. sweeps -------------------------------------------------------------------------------------
    section(f"sweep of {args.runs} runs")
    seeds = args.runs // 10
    values = [float(f"{0.05 * i:.2f}") for i in range(10)]
    base = {"network": {"kind": "bernoulli"}}
    t0 = time.perf_counter()
    local = etcoop.sweep("paper", params={"network.loss_prob": values}, seeds=seeds, set=base, jobs=2)
    t_local = time.perf_counter() - t0
    print(f"local (rayon, 2 threads): {t_local:.2f} s, {sum(r['diverged'] for r in local)} diverged")

    t0 = time.perf_counter()
    subprocess.run([args.cli, "sweep", "paper", "--param", "network.loss_prob=0:0.45:0.05", "--seeds",
                    str(seeds), "--jobs", "2", "--no-plot", "--set", 'network={kind="bernoulli"}',
                    "--out", str(tmp / "sweep")], check=True, capture_output=True)
    t_cli = time.perf_counter() - t0
    print(f"CLI `etcoop sweep --jobs 2` (incl. writing sweep.csv/json): {t_cli:.2f} s")

    from dask.distributed import Client, LocalCluster  # noqa: E402

    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    t_start = time.perf_counter() - t0
    t0 = time.perf_counter()
    dist = etcoop.sweep("paper", params={"network.loss_prob": values}, seeds=seeds, set=base,
                        client=client)
    t_dask = time.perf_counter() - t0
    client.close()
    cluster.close()
    assert dist == local, "records differ between the local and the Dask sweep"
    print(f"LocalCluster(n_workers=2, processes=True): start {t_start:.2f} s, sweep {t_dask:.2f} s "
          f"-> overhead {(t_dask / t_local - 1) * 100:+.1f} % vs local; records identical")


if __name__ == "__main__":
    main()
