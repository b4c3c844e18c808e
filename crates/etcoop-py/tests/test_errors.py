"""Bad input raises etcoop.ScenarioError with the CLI's message and the field's path."""
from __future__ import annotations

import pickle

import numpy as np
import pytest

import etcoop
from conftest import run_cli


def cli_error(cli, *sets: str, scenario: str = "paper") -> str:
    args = ["run", scenario, "--no-plot", "--out", "/nonexistent/never-written"]
    for s in sets:
        args += ["--set", s]
    p = run_cli(cli, *args, check=False)
    assert p.returncode == 2, p.stderr
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ")
    return line[len("error: "):]


@pytest.mark.parametrize(
    "set_text, py_set, field",
    [
        ("trigger.xi=2", {"trigger.xi": 2}, "trigger.xi"),
        ("trigger.xi=abc", {"trigger.xi": "abc"}, "trigger.xi"),
        ("arms.0.links.1.mass=-1.0", {"arms.0.links.1.mass": -1.0}, "arms[0].links[1].mass"),
        ("controller.nonsense=1", {"controller.nonsense": 1}, "controller.nonsense"),
        ("network.kind=carrier-pigeon", {"network.kind": "carrier-pigeon"}, "network.kind"),
        ("sample_time=0.3", {"sample_time": 0.3}, "duration"),
    ],
)
def test_field_errors_match_the_cli(cli, set_text, py_set, field):
    expected = cli_error(cli, set_text)
    with pytest.raises(etcoop.ScenarioError) as e:
        etcoop.load("paper", set=py_set)
    assert str(e.value) == expected
    assert e.value.field == field
    assert e.value.kind == "field"
    assert e.value.origin == "built-in `paper`"
    assert isinstance(e.value, ValueError)
    # The same through run, Simulation and the list-of-strings form.
    for call in (
        lambda: etcoop.run("paper", set=py_set),
        lambda: etcoop.Simulation("paper", set=py_set),
        lambda: etcoop.load("paper", set=[set_text]),
    ):
        with pytest.raises(etcoop.ScenarioError) as e2:
            call()
        assert str(e2.value) == expected and e2.value.field == field


def test_edited_dict_is_validated_with_the_field_path():
    sc = etcoop.load("paper")
    sc["controller"]["c2"] = [30.0, "fast", 30.0]
    with pytest.raises(etcoop.ScenarioError) as e:
        sc.validate()
    assert e.value.field == "controller.c2[1]"
    sc = etcoop.load("paper")
    sc["object"]["mass"] = None
    with pytest.raises(etcoop.ScenarioError) as e:
        etcoop.run(sc)
    assert e.value.field == "object.mass"
    assert "None" in str(e.value)
    sc = etcoop.load("paper")
    del sc["duration"]
    with pytest.raises(etcoop.ScenarioError) as e:
        sc.validate()
    assert e.value.field == "duration"


def test_override_errors_name_the_key(cli):
    expected = cli_error(cli, "gravity.x=1")
    with pytest.raises(etcoop.ScenarioError) as e:
        etcoop.load("paper", set=["gravity.x=1"])
    assert str(e.value) == expected
    assert e.value.kind == "override" and e.value.field == "gravity.x"
    with pytest.raises(etcoop.ScenarioError) as e:
        etcoop.load("paper", set={"arms.5.name": "x"})
    assert e.value.kind == "override" and e.value.field == "arms.5.name"
    assert "index 5 out of range" in str(e.value)


def test_missing_file_and_syntax_errors(tmp_path, cli):
    with pytest.raises(etcoop.ScenarioError) as e:
        etcoop.load(str(tmp_path / "nope.toml"))
    assert e.value.kind == "not_found" and e.value.field is None
    f = tmp_path / "bad.toml"
    f.write_text('name = "x"\nduration = = 3\n')
    with pytest.raises(etcoop.ScenarioError) as e:
        etcoop.load(f)  # os.PathLike works too
    assert e.value.kind == "parse" and e.value.line == 2
    p = run_cli(cli, "run", str(f), "--out", str(tmp_path / "o"), check=False)
    assert p.stderr.strip().splitlines()[-1] == f"error: {e.value}"


def test_errors_pickle_with_their_attributes():
    with pytest.raises(etcoop.ScenarioError) as e:
        etcoop.load("paper", set={"trigger.xi": 2})
    back = pickle.loads(pickle.dumps(e.value))
    assert (str(back), back.field, back.kind) == (str(e.value), "trigger.xi", "field")


def test_sweep_names_the_grid_point_and_field(cli, tmp_path):
    with pytest.raises(etcoop.ScenarioError) as e:
        etcoop.sweep("paper", params={"trigger.xi": [0.5, 1.5]}, seeds=1)
    assert e.value.field == "trigger.xi"
    assert e.value.point == "trigger.xi=1.5"
    assert str(e.value).startswith("sweep grid point trigger.xi=1.5: ")
    p = run_cli(cli, "sweep", "paper", "--param", "trigger.xi=0.5:1.5:1", "--seeds", "1",
                "--out", str(tmp_path), check=False)
    assert p.returncode == 2
    assert p.stderr.strip().splitlines()[-1] == f"error: {e.value}"


def test_bad_block_objects_are_type_errors():
    with pytest.raises(TypeError, match="update"):
        etcoop.run("paper-passive", controller=object())
    with pytest.raises(TypeError, match="decide"):
        etcoop.run("paper-passive", trigger=object())


class Zero:
    """A Python controller: it exposes no Lyapunov signals."""

    def update(self, m, r):
        return [0.0] * 6


@pytest.mark.parametrize("scenario, rule", [("paper", "lyapunov"), ("paper-et-smc", "state-error")])
def test_a_trigger_that_needs_signals_is_a_simulation_error(scenario, rule):
    # The paper's Lyapunov rule (and ET-SMC's state-error rule) needs the controller's signals,
    # which a Python controller does not expose: the run cannot start, and says why, before
    # any step.
    for call in (
        lambda: etcoop.run(scenario, controller=Zero()),
        lambda: etcoop.Simulation(scenario, controller=Zero()),
    ):
        with pytest.raises(etcoop.SimulationError) as e:
            call()
        msg = str(e.value)
        assert "needs a controller that exposes its Lyapunov signals" in msg, msg
        assert f"`{rule}`" in msg and "cannot run with the scenario's trigger" in msg
    # With a rule that needs no signals the same controller runs.
    r = etcoop.run("paper", set={"trigger": {"kind": "tt"}}, controller=Zero())
    assert r.summary["samples"] > 1


class Says:
    def __init__(self, value):
        self.value = value

    def decide(self, ctx):
        return self.value


@pytest.mark.parametrize(
    "value, shown",
    [("yes", "str"), (1, "int"), (None, "NoneType"), (1.0, "float"),
     (np.array([True]), "numpy.ndarray")],
)
def test_decide_must_return_a_bool(value, shown):
    with pytest.raises(TypeError) as e:
        etcoop.run("paper-passive", trigger=Says(value))
    msg = str(e.value)
    assert "trigger.decide() must return a bool" in msg, msg
    assert f"got {shown}" in msg, msg
    sim = etcoop.Simulation("paper-passive", trigger=Says(value))
    with pytest.raises(TypeError, match=r"trigger\.decide\(\) must return a bool"):
        sim.step()


@pytest.mark.parametrize("value", [True, False, np.True_, np.False_, np.float64(2.0) > 1])
def test_decide_accepts_bool_and_numpy_bool(value):
    r = etcoop.run("paper-passive", trigger=Says(value))
    comm = r.summary["communication"]
    # The first sample always transmits; True sends at every evaluation.
    assert comm["evaluations"] >= 100
    assert comm["transmissions"] == (comm["evaluations"] if bool(value) else 1)
