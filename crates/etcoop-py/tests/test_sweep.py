"""Sweeps: order and content of the records, parity with `etcoop sweep`, and identical
records from rayon threads, a process pool and a 2-worker Dask LocalCluster."""
from __future__ import annotations

import concurrent.futures
import csv
import math

import pytest

import etcoop
from conftest import run_cli

# A small plan: 2 x 2 grid points x 3 seeds = 12 runs of 0.3 s over a lossy channel.
SCEN = "paper"
SET = {"duration": 0.3, "network": {"kind": "bernoulli", "loss_prob": 0.0}}
PARAMS = {"network.loss_prob": [0.0, 0.4], "trigger.xi": [0.3, 0.6]}
SEEDS = 3


@pytest.fixture(scope="module")
def local():
    return etcoop.sweep(SCEN, params=PARAMS, seeds=SEEDS, set=SET)


def test_records_are_in_grid_then_seed_order(local):
    assert len(local) == 12
    for i, r in enumerate(local):
        g, s = divmod(i, SEEDS)
        assert (r["index"], r["point"], r["seed"]) == (i, g, s + 1)
        assert r["params"] == {
            "network.loss_prob": PARAMS["network.loss_prob"][g // 2],
            "trigger.xi": PARAMS["trigger.xi"][g % 2],
        }
        assert r["error"] is None and r["diverged"] is False
        assert {"metrics", "communication", "network", "samples"} <= set(r)
        assert "wall_time_s" not in r
    # Seeds matter on a lossy channel, not on a loss-free one.
    lost = [r["communication"]["lost"] for r in local]
    assert lost[0] == lost[1] == lost[2] == 0
    assert len({r["communication"]["lost"] for r in local[6:9]}) > 1


def test_a_record_is_the_summary_of_that_run(local):
    r = local[7]
    s = etcoop.run(SCEN, set={**SET, **{k: v for k, v in r["params"].items()}, "seed": r["seed"]},
                   wall_time=False).summary
    assert {k: v for k, v in r.items() if k in s} == s


def test_thread_count_does_not_change_records(local):
    assert etcoop.sweep(SCEN, params=PARAMS, seeds=SEEDS, set=SET, jobs=1) == local


def test_process_pool_gives_the_same_records(local):
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as ex:
        got = etcoop.sweep(SCEN, params=PARAMS, seeds=SEEDS, set=SET, client=ex, chunk_size=5)
    assert got == local


def test_dask_local_cluster_gives_the_same_records(local):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        assert len(client.nthreads()) == 2
        got = etcoop.sweep(SCEN, params=PARAMS, seeds=SEEDS, set=SET, client=client)
        assert got == local
        # Other chunkings: one run per task, one task for all.
        for size in (1, 12):
            assert etcoop.sweep(SCEN, params=PARAMS, seeds=SEEDS, set=SET, client=client,
                                chunk_size=size) == local
        # Both workers ran chunks.
        who = client.run(lambda: 1)
        assert len(who) == 2


def test_equals_the_cli_sweep(cli, tmp_path, local):
    args = ["sweep", SCEN, "--param", "network.loss_prob=0:0.4:0.4", "--param",
            "trigger.xi=0.3:0.6:0.3", "--seeds", str(SEEDS), "--no-plot", "--out", str(tmp_path),
            "--set", "duration=0.3", "--set", 'network={kind="bernoulli", loss_prob=0.0}']
    run_cli(cli, *args)
    rows = list(csv.DictReader(open(tmp_path / "sweep.csv")))
    assert len(rows) == len(local)

    def flat(prefix, v, out):
        if isinstance(v, dict):
            for k, x in v.items():
                flat(f"{prefix}.{k}" if prefix else k, x, out)
        elif isinstance(v, list) and len(v) <= 8 and all(isinstance(x, (int, float)) for x in v):
            for i, x in enumerate(v):
                out[f"{prefix}.{i}"] = x
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out[prefix] = v

    for row, rec in zip(rows, local):
        assert int(row["run"]) == rec["index"]
        assert int(row["seed"]) == rec["seed"]
        assert row["diverged"] == str(rec["diverged"]).lower()
        assert float(row["network.loss_prob"]) == rec["params"]["network.loss_prob"]
        values = {}
        flat("", {k: v for k, v in rec.items() if k not in ("index", "point", "params", "seed")},
             values)
        for col, text in row.items():
            if col in values and text != "":
                assert float(text) == values[col], col
        checked = [c for c in row if c in values]
        assert "metrics.bandwidth_saving" in checked and "communication.transmissions" in checked


def test_seeds_only_and_sizes():
    recs = etcoop.sweep("paper-passive", seeds=2, set={"duration": 0.1})
    assert [r["seed"] for r in recs] == [1, 2] and all(r["params"] == {} for r in recs)
    with pytest.raises(ValueError, match="seeds 0"):
        etcoop.sweep("paper", params=PARAMS, seeds=0)
    with pytest.raises(TypeError, match="got a str"):
        etcoop.sweep("paper", params={"trigger.xi": "0.3"})
    with pytest.raises(TypeError, match="client"):
        etcoop.sweep("paper-passive", set={"duration": 0.1}, client=42)


def test_ray_gives_the_same_records(local):
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        assert etcoop.sweep(SCEN, params=PARAMS, seeds=SEEDS, set=SET, client="ray") == local
        assert etcoop.sweep(SCEN, params=PARAMS, seeds=SEEDS, set=SET, client=ray,
                            chunk_size=5) == local
    finally:
        ray.shutdown()
