"""The steppable loop from Python: stepping, state access, Λ̂, equality with run()."""
from __future__ import annotations

import numpy as np
import pytest

import etcoop


# The step counts and instants below assume this timing (pinned: the built-in may change).
PIN = {"sample_time": 0.01, "duration": 6.28}


def test_stepping_in_pieces_equals_one_run():
    a = etcoop.run("paper", set=PIN, wall_time=False)
    sim = etcoop.Simulation("paper", set=PIN)
    assert sim.status == "running" and sim.steps_done == 0
    assert sim.total_steps == 629
    assert sim.step() == "running"
    assert sim.t == pytest.approx(0.01)
    assert sim.run_until(1.0) == "running"
    assert sim.t == pytest.approx(1.0)
    with pytest.raises(RuntimeError, match="not over"):
        sim.result()
    assert sim.run() == "finished"
    assert sim.step() == "finished"  # a no-op once over
    b = sim.result()
    s = dict(b.summary)
    s.pop("wall_time_s", None)
    assert s == a.summary
    for k in a.trace:
        np.testing.assert_array_equal(a.trace[k], b.trace[k])


def test_state_access_matches_the_trace():
    sim = etcoop.Simulation("paper", set=PIN)
    sim.run_until(0.5)
    sim.step()  # records the row of t = 0.5 and integrates to 0.51
    t = sim.trace
    nrows = len(t["t"])
    assert t["t"][-1] == pytest.approx(0.5)
    assert sim.t == pytest.approx(0.51)
    q, qd, xo, xv = sim.q, sim.qd, sim.object_pose, sim.object_twist
    assert q.shape == qd.shape == (6,)
    assert xo.shape == xv.shape == (3,)
    np.testing.assert_array_equal(sim.state, np.concatenate([q, qd, xo, xv]))
    assert sim.wrenches.shape == sim.internal_wrenches.shape == (6,)
    # The held torque is the last row's torque (no delivery inside the interval).
    cols = [f"tau{a}_{j}" for a in (1, 2) for j in (1, 2, 3)]
    np.testing.assert_array_equal(sim.held_torque, [t[c][-1] for c in cols])
    assert sim.comm["evaluations"] == nrows
    assert sim.comm["transmissions"] == int(t["sent"].sum())
    # The trace's next row will be this state: step once more and compare.
    sim.step()
    t2 = sim.trace
    np.testing.assert_array_equal([t2["px"][-1], t2["pz"][-1], t2["phi"][-1]], xo)
    np.testing.assert_array_equal([t2[f"q{a}_{j}"][-1] for a in (1, 2) for j in (1, 2, 3)], q)


def test_lambda_hat_adapts_and_is_a_named_state_part():
    sim = etcoop.Simulation("paper")
    lam0 = sim.lambda_hat.copy()
    parts = sim.state_parts
    assert set(parts) >= {"lambda_hat"}
    np.testing.assert_array_equal(parts["lambda_hat"], lam0)
    total = sum(len(v) for v in parts.values())
    assert total == len(sim.controller_state)
    sim.run()
    assert np.max(np.abs(sim.lambda_hat - lam0)) > 0
    # Λ̂(0) is the scenario's initial estimate (its value depends on the built-in's
    # initial_estimate/model_error, which change): a fresh simulation starts from the same.
    np.testing.assert_array_equal(etcoop.Simulation("paper").lambda_hat, lam0)
    # Controllers without estimates have none.
    assert etcoop.Simulation("paper-passive").lambda_hat is None


def test_diverging_run_is_reported_not_raised():
    sim = etcoop.Simulation("paper-gains")
    assert sim.run() == "diverged"
    assert sim.error
    r = sim.result()
    assert r.diverged and r.summary["diverged_at_s"] is not None
    assert np.all(np.isfinite(np.column_stack(list(r.trace.values()))))


def test_a_callback_may_not_reenter_its_simulation():
    holder = {}

    class Peek:
        def update(self, m, r):
            holder["sim"].q  # the loop is busy stepping
            return np.zeros(6)

    sim = etcoop.Simulation("paper-passive", controller=Peek())
    holder["sim"] = sim
    with pytest.raises(RuntimeError, match="busy"):
        sim.step()
