"""Custom controllers and triggers written in Python, run inside the Rust loop."""
from __future__ import annotations

import traceback

import numpy as np
import pytest

import etcoop
from conftest import n_evaluations


class ObjectPD:
    """A PD on the object pose, w = M_o ẍ_d + K_p e + K_d ė + G_o (gains in N/m, N·m/rad),
    distributed to the arms by the grasp map's pseudo-inverse (no internal force), plus each
    arm's gravity and Coriolis torques: τ_i = G_i + C_i q̇_i + J_iᵀ F_i."""

    name = "python-object-pd"

    def __init__(self, model: etcoop.Model, kp=(8000.0, 8000.0, 1000.0), kd=(400.0, 400.0, 40.0)):
        self.model = model
        self.kp, self.kd = np.asarray(kp), np.asarray(kd)
        self.Mo = np.diag([model.object_mass, model.object_mass, model.object_inertia])
        self.Go = model.gravity_wrench()
        self.calls = 0

    def update(self, m: etcoop.Measurement, r: etcoop.Reference):
        self.calls += 1
        w = self.Mo @ r.a + self.kp * (r.x - m.xo) + self.kd * (r.v - m.xod) + self.Go
        F = np.linalg.pinv(self.model.grasp_map(m.xo)) @ w
        tau, o = [], 0
        q, qd = m.q, m.qd
        for i, n in enumerate(self.model.dofs):
            d = self.model.dynamics(i + 1, q[o:o + n], qd[o:o + n])
            tau.append(d["G"] + d["C"] @ qd[o:o + n] + d["J"].T @ F[3 * i:3 * i + 3])
            o += n
        return np.concatenate(tau)


TT = {"trigger": {"kind": "tt"}}


def test_python_pd_on_the_object_tracks_the_lemniscate():
    pd = ObjectPD(etcoop.Model("paper"))
    r = etcoop.run("paper", set=TT, controller=pd)
    s = r.summary
    assert not r.diverged, s["divergence_reason"]
    assert s["controller"] == "python-object-pd"
    assert pd.calls == s["communication"]["evaluations"] == n_evaluations("paper")
    e_max = s["metrics"]["max_error_after_window"]
    # Tracks: after the 2 s transient the position error stays below 1 cm and the orientation
    # error below 0.05 rad (measured: 5.1 mm, 0.2 mm, 0.018 rad; a PD keeps an offset under
    # the paper's disturbance τ_d). The lemniscate spans 10 cm and the start is 5 cm off;
    # gravity compensation alone drifts by 20-50 cm.
    assert max(e_max[0], e_max[1]) < 1e-2 and e_max[2] < 0.05, e_max
    g = etcoop.run("paper", set={**TT, "controller": {"kind": "gravity-compensation"}})
    g_max = g.summary["metrics"]["max_error_after_window"]
    assert max(e_max[:2]) < 0.05 * max(g_max[:2]), (e_max, g_max)
    # The trace's error columns agree with the summary.
    t = r.trace
    late = t["t"] >= 2.0
    assert np.max(np.abs(t["epx"][late])) == pytest.approx(e_max[0], abs=1e-15)
    # And the PD does not squeeze the bar: internal force stays small.
    assert s["metrics"]["internal_force_rms_after_window"] < 5.0


def test_python_trigger_decisions_are_counted():
    class Threshold:
        """The fixed-threshold rule in Python: send when some |e_m,j| >= m."""

        name = "python-threshold"

        def __init__(self, m):
            self.m = m
            self.k = 0
            self.fired = 0
            self.sent_calls = 0
            self.saw_signals = False

        def decide(self, ctx: etcoop.TriggerContext) -> bool:
            self.k += 1
            self.saw_signals |= ctx.lyapunov is not None and ctx.dissipation is not None
            assert ctx.em.shape == (6,) and ctx.first == (self.sent_calls == 0)
            np.testing.assert_array_equal(ctx.em, ctx.tau - ctx.tau_sent)
            fire = bool(np.any(np.abs(ctx.em) >= self.m))
            self.fired += fire or ctx.first
            return fire

        def on_sent(self, ctx):
            self.sent_calls += 1

    trig = Threshold(1.0)
    r = etcoop.run("paper", trigger=trig, wall_time=False)  # the proposed controller, our rule
    assert not r.diverged, r.summary["divergence_reason"]
    c = r.summary["communication"]
    assert c["trigger"] == "python-threshold"
    assert trig.k == c["evaluations"] == n_evaluations("paper")
    assert c["transmissions"] == trig.fired == trig.sent_calls
    assert int(r.trace["sent"].sum()) == c["transmissions"]
    assert 20 < c["transmissions"] < n_evaluations("paper")
    assert trig.saw_signals
    # The same rule built in gives the same run, bit for bit.
    b = etcoop.run("paper", set={"trigger": {"kind": "fixed", "m": 1.0}}, wall_time=False)
    c.pop("trigger")
    b.summary["communication"].pop("trigger")
    assert b.summary == r.summary
    for k in b.trace:
        np.testing.assert_array_equal(b.trace[k], r.trace[k])


def test_first_sample_transmits_whatever_decide_says():
    class Never:
        def decide(self, ctx):
            return False

    r = etcoop.run("paper", set={"duration": 0.5}, trigger=Never())
    assert r.summary["communication"]["transmissions"] == 1


def test_controller_exception_surfaces_with_its_traceback():
    class Broken:
        def __init__(self):
            self.k = 0

        def update(self, m, r):
            self.k += 1
            if self.k == 5:
                raise ZeroDivisionError("boom at the fifth sample")
            return np.zeros(6)

    with pytest.raises(ZeroDivisionError, match="boom at the fifth sample") as e:
        etcoop.run("paper", set=TT, controller=Broken())
    frames = [f.name for f in traceback.extract_tb(e.value.__traceback__)]
    assert "update" in frames
    # Stepped: the exception is raised by the step that ran the callback; the run is over.
    sim = etcoop.Simulation("paper", set=TT, controller=Broken())
    for _ in range(4):
        assert sim.step() == "running"
    with pytest.raises(ZeroDivisionError):
        sim.step()
    assert sim.status == "diverged"
    assert "boom" in sim.error


def test_bad_torque_vector_is_a_value_error():
    class Short:
        def update(self, m, r):
            return [0.0, 1.0]

    with pytest.raises(ValueError, match="returned 2 torques, the system has 6 joints"):
        etcoop.run("paper", set=TT, controller=Short())

    class NotNumbers:
        def update(self, m, r):
            return "torque"

    with pytest.raises(TypeError, match="sequence of floats"):
        etcoop.run("paper", set=TT, controller=NotNumbers())


def test_trigger_exception_surfaces():
    class Bad:
        def decide(self, ctx):
            raise KeyError("no such rule")

    with pytest.raises(KeyError, match="no such rule"):
        etcoop.run("paper", trigger=Bad())


def test_python_zero_controller_equals_the_passive_builtin():
    """A Python block that returns what the built-in returns gives the same bits."""

    class Zero:
        name = "none"

        def update(self, m, r):
            assert r is None  # paper-passive has no reference
            return np.zeros(6)

    a = etcoop.run("paper-passive", wall_time=False)
    b = etcoop.run("paper-passive", wall_time=False, controller=Zero())
    assert a.summary == b.summary
    for k in a.trace:
        np.testing.assert_array_equal(a.trace[k], b.trace[k])


def test_reset_is_called_at_the_start():
    class Resettable:
        def __init__(self):
            self.resets = 0

        def reset(self):
            self.resets += 1

        def update(self, m, r):
            return np.zeros(6)

    c = Resettable()
    etcoop.Simulation("paper-passive", controller=c)
    etcoop.run("paper-passive", controller=c)
    assert c.resets == 2
