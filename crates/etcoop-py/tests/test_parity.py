"""Parity with the CLI of the same build: every built-in's summary and trace, overrides,
dynamics and URDF export."""
from __future__ import annotations

import json

import numpy as np
import pytest

import etcoop
from conftest import read_summary, read_trace, run_cli

BUILTINS = [name for name, _ in etcoop.scenarios()]


def test_builtins_are_listed_like_the_cli(cli):
    out = run_cli(cli, "scenarios").stdout
    listed = [line.split()[0] for line in out.splitlines() if line.strip()]
    assert listed == BUILTINS
    assert etcoop.scenario_source("paper") == run_cli(cli, "scenarios", "--print", "paper").stdout


@pytest.mark.parametrize("name", BUILTINS)
def test_builtin_summary_and_trace_equal_the_cli(cli, tmp_path, name):
    p = run_cli(cli, "run", name, "--no-wall-time", "--no-plot", "--out", str(tmp_path))
    ref = read_summary(tmp_path / "summary.json")
    r = etcoop.run(name, wall_time=False)
    assert r.summary == ref
    assert r.diverged == ref["diverged"]
    assert (p.returncode == 3) == ref["diverged"]
    trace = read_trace(tmp_path / "trace.csv")
    assert list(r.trace) == list(trace) == list(r.columns)
    for col, ref_col in trace.items():
        got = r.trace[col]
        assert got.dtype == np.float64 and got.shape == ref_col.shape, col
        np.testing.assert_allclose(got, ref_col, rtol=0, atol=1e-12, err_msg=col)


def test_paper_px_equals_the_cli_column(cli, tmp_path):
    run_cli(cli, "run", "paper", "--no-plot", "--out", str(tmp_path))
    px = read_trace(tmp_path / "trace.csv")["px"]
    got = etcoop.run("paper").trace["px"]
    assert np.max(np.abs(got - px)) <= 1e-12


def test_wall_time_is_reported_unless_disabled():
    assert etcoop.run("paper-passive").summary["wall_time_s"] > 0
    assert "wall_time_s" not in etcoop.run("paper-passive", wall_time=False).summary


@pytest.mark.parametrize(
    "py_set, cli_sets",
    [
        ({"trigger.xi": 0.5}, ["trigger.xi=0.5"]),
        (["trigger.xi=0.5", "duration=2"], ["trigger.xi=0.5", "duration=2"]),
        (
            {"network": {"kind": "bernoulli", "loss_prob": 0.3}, "seed": 7, "duration": 2.0},
            ['network={kind="bernoulli", loss_prob=0.3}', "seed=7", "duration=2.0"],
        ),
        ({"arms.0.links.1.mass": 1.4, "controller.model_error": 0.2}, ["arms.0.links.1.mass=1.4", "controller.model_error=0.2"]),
    ],
)
def test_overrides_equal_cli_set(cli, tmp_path, py_set, cli_sets):
    args = ["run", "paper", "--no-wall-time", "--no-plot", "--out", str(tmp_path)]
    for s in cli_sets:
        args += ["--set", s]
    run_cli(cli, *args)
    r = etcoop.run("paper", set=py_set, wall_time=False)
    assert r.summary == read_summary(tmp_path / "summary.json")


def test_edited_scenario_runs_like_the_cli_with_set(cli, tmp_path):
    sc = etcoop.load("paper")
    sc["trigger"]["xi"] = 0.4
    sc.set("controller.c3", 150.0)
    run_cli(cli, "run", "paper", "--set", "trigger.xi=0.4", "--set", "controller.c3=150.0",
            "--no-wall-time", "--no-plot", "--out", str(tmp_path))
    assert etcoop.run(sc, wall_time=False).summary == read_summary(tmp_path / "summary.json")
    # The TOML text of the edited scenario is a file the CLI runs to the same result.
    f = tmp_path / "edited.toml"
    f.write_text(sc.to_toml())
    out2 = tmp_path / "b"
    run_cli(cli, "run", str(f), "--no-wall-time", "--no-plot", "--out", str(out2))
    assert read_summary(out2 / "summary.json") == read_summary(tmp_path / "summary.json")
    assert etcoop.run(str(f), wall_time=False).summary == read_summary(out2 / "summary.json")


def test_load_does_not_alias_and_copies_deeply():
    a = etcoop.load("paper")
    b = a.copy()
    xi = a["trigger"]["xi"]
    b["trigger"]["xi"] = xi / 2
    assert a["trigger"]["xi"] == xi != b["trigger"]["xi"]
    assert a.origin == b.origin == "built-in `paper`"
    m = a.get_path("arms.1.links.0.mass")
    b["arms"][1]["links"][0]["mass"] = 2 * m
    assert a.get_path("arms.1.links.0.mass") == m


SPATIAL = [n for n in BUILTINS if etcoop.Model(n).spatial]


def dyn_cases():
    yield "paper", 1, [0.1, 0.2, 0.3], None
    yield "paper", 2, [-0.4, 1.1, 0.7], [0.5, -0.2, 0.3]
    for name in SPATIAL[:1]:
        n = etcoop.Model(name).dofs[0]
        yield name, 1, [0.1 * (j + 1) for j in range(n)], [0.05 * (j - 1) for j in range(n)]


@pytest.mark.parametrize("name, arm, q, qd", list(dyn_cases()))
def test_dynamics_equal_the_cli(cli, name, arm, q, qd):
    args = ["dynamics", name, "--arm", str(arm), "--q", ",".join(map(str, q)), "--json"]
    if qd:
        args += ["--qd", ",".join(map(str, qd))]
    ref = json.loads(run_cli(cli, *args).stdout)
    d = etcoop.dynamics(name, arm=arm, q=q, qd=qd)
    assert set(d) == set(ref)
    for k, v in ref.items():
        np.testing.assert_array_equal(np.asarray(d[k]), np.asarray(v), err_msg=k)
    m = etcoop.Model(name)
    np.testing.assert_array_equal(m.dynamics(arm, np.array(q), qd)["M"], d["M"])


def test_there_is_a_spatial_builtin():
    assert SPATIAL, "no spatial built-in: the spatial cases above test nothing"


@pytest.mark.parametrize("name", ["paper"] + SPATIAL[:1])
def test_urdf_equals_the_cli(cli, name):
    for arm in range(1, etcoop.Model(name).n_arms + 1):
        ref = run_cli(cli, "export-urdf", name, "--arm", str(arm)).stdout
        assert etcoop.export_urdf(name, arm=arm) == ref
        assert etcoop.Model(name).urdf(arm) == ref


def test_model_grasp_map_holds_the_object_like_gravity_compensation():
    m = etcoop.Model("paper")
    xo = np.array([0.15, 0.10, 0.0])
    W = m.grasp_map(xo)
    assert W.shape == (3, 3 * m.n_arms)
    F = np.linalg.pinv(W) @ m.gravity_wrench()
    # docs/outputs.md: held still at the start pose, each arm carries half the weight.
    np.testing.assert_allclose(F, [0, 24.5, 0, 0, 24.5, 0], atol=1e-12)


def test_to_pandas_has_the_trace_columns():
    pd = pytest.importorskip("pandas")
    r = etcoop.run("paper-passive")
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert df.index.name == "t"
    assert list(df.reset_index().columns) == r.columns  # trace.csv's columns (t the index)
    np.testing.assert_array_equal(df["pz"].to_numpy(), r.trace["pz"])
