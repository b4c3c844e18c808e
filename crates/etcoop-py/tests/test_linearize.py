"""etcoop.linearize: the closed chain on its minimal coordinates (docs/python.md, "Linearisation").

- the 3-D SCORBOT chain under the held gravity-compensation torque at t = 0 has one unstable real
  pole, the sway mode, at 6.08 /s (measured independently on the exported URDFs);
- a short nonlinear simulation from a small perturbation (the scenario's plant holding the same
  torque) grows as the linear model predicts;
- the planar chain: 3 coordinates, the operating point of the run, C = [I 0], D = 0;
- to_control() gives a control.StateSpace with the same poles; bad arguments raise.
"""
from __future__ import annotations

import numpy as np
import pytest

import etcoop

# paper-3d-passive holding the bar: gravity compensation and paper-3d's effort limits (the
# stall-derived ones of the passive scenario cannot hold 5 kg).
LIMITS = {f"arms.{i}.effort_limits": [50.0, 50.0, 50.0, 20.0, 20.0] for i in (0, 1)}
GRAVITY_HOLD = {"controller.kind": "gravity-compensation", **LIMITS}


@pytest.fixture(scope="module")
def sway():
    return etcoop.linearize("paper-3d-passive", t=0.0, set=GRAVITY_HOLD)


def test_the_3d_chain_has_one_unstable_real_sway_pole(sway):
    assert sway.coordinates == ["p_x", "p_z", "phi", "rho"]
    assert sway.states[4:] == ["p_x_dot", "p_z_dot", "phi_dot", "rho_dot"]
    assert sway.inputs[0] == "tau1_1" and len(sway.inputs) == 10
    assert sway.A.shape == (8, 8) and sway.B.shape == (8, 10)
    np.testing.assert_array_equal(sway.C, np.hstack([np.eye(4), np.zeros((4, 4))]))
    np.testing.assert_array_equal(sway.D, np.zeros((4, 10)))
    assert np.abs(sway.u0).max() > 1.0, "the gravity torque is held"
    assert np.abs(sway.xdot0).max() < 1e-6, "an equilibrium"
    assert sway.accuracy < 1e-6
    unstable = sway.unstable_poles()
    assert len(unstable) == 1, sway.poles()
    pole = unstable[0]
    assert abs(pole.imag) < 1e-9
    # Independent check (the exported URDFs, grasp constraint, frictionless joints, holding
    # torque): 6.08 /s.
    assert pole.real == pytest.approx(6.08, rel=0.03)
    # A conservative chain at rest: its mirror −λ is a pole too.
    assert np.min(np.abs(sway.poles() + pole.real)) < 1e-4


def test_a_small_perturbation_grows_as_the_linear_model_predicts(sway):
    # The nonlinear plant: the same scenario started 1e-5 m off in p_x, every sample holding the
    # torque of the operating point (a Python controller returning it).
    tau = sway.u0.copy()

    class Hold:
        def update(self, m, r):
            return tau

    dx = 1e-5
    x0 = sway.x0
    sc = etcoop.load("paper-3d-passive", set={"duration": 0.6, **LIMITS})
    pos = sc["object"]["initial_position"]
    sc["object"]["initial_position"] = [pos[0] + dx, pos[1], pos[2]]
    r = etcoop.run(sc, controller=Hold())
    assert not r.diverged
    t = r.trace["t"]
    dev = np.stack([r.trace["px"] - x0[0], r.trace["pz"] - x0[1], r.trace["phi"] - x0[2]], axis=1)
    # The start is on the manifold: the state is (ξ₀ + δ, 0), a slightly different equilibrium
    # torque notwithstanding (the held torque is the one of ξ₀).
    lin = sway.simulate(np.r_[dx, 0, 0, 0, 0, 0, 0, 0], t)[:, :3]
    scale = np.abs(lin[-1]).max()
    growth = np.abs(dev[-1, 0]) / dx
    assert growth > 5, growth
    assert np.abs(dev - lin).max() < 0.03 * scale, (dev[-1], lin[-1])


def test_the_planar_chain_about_a_simulated_state():
    lin = etcoop.linearize("paper", t=0.5)
    assert lin.coordinates == ["p_x", "p_z", "phi"]
    assert lin.A.shape == (6, 6) and lin.B.shape == (6, 6)
    np.testing.assert_array_equal(lin.A[:3, :3], np.zeros((3, 3)))
    np.testing.assert_array_equal(lin.A[:3, 3:], np.eye(3))
    assert lin.accuracy < 1e-6
    assert lin.t == pytest.approx(0.5)
    # The operating point is the run's state at 0.5 s.
    sim = etcoop.Simulation("paper")
    sim.run_until(0.5)
    np.testing.assert_allclose(lin.x0, np.r_[sim.object_pose, sim.object_twist], atol=1e-12)
    # A given state and torque replace the simulated ones.
    x = lin.x0 + np.r_[1e-3, 0, 0, 0, 0, 0]
    other = etcoop.linearize("paper", t=0.5, state=x, torque=np.zeros(6))
    np.testing.assert_array_equal(other.x0, x)
    np.testing.assert_array_equal(other.u0, np.zeros(6))
    assert not np.allclose(other.A, lin.A)


def test_to_control_gives_a_state_space_with_the_same_poles(sway):
    control = pytest.importorskip("control")
    ss = sway.to_control()
    assert isinstance(ss, control.StateSpace)
    np.testing.assert_allclose(np.sort_complex(ss.poles()), np.sort_complex(sway.poles()),
                               rtol=1e-8, atol=1e-8)
    assert list(ss.input_labels) == sway.inputs
    assert list(ss.output_labels) == sway.coordinates


def test_to_control_without_python_control_is_a_clear_import_error(sway, monkeypatch):
    import builtins

    real = builtins.__import__

    def no_control(name, *a, **k):
        if name == "control":
            raise ImportError("No module named 'control'")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_control)
    with pytest.raises(ImportError, match="pip install control"):
        sway.to_control()


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="t = 99"):
        etcoop.linearize("paper", t=99)
    with pytest.raises(ValueError, match="state: expected 6 values"):
        etcoop.linearize("paper", state=[0.0, 0.0])
    with pytest.raises(ValueError, match="torque: expected 6 joint torques"):
        etcoop.linearize("paper", torque=[1.0])
    with pytest.raises(ValueError, match="step"):
        etcoop.linearize("paper", step=-1)
    with pytest.raises(etcoop.ScenarioError):
        etcoop.linearize("paper", set={"trigger.xi": "x"})
    # A state the chart cannot reach (the arms cannot hold the object 3 m away).
    with pytest.raises(etcoop.SimulationError, match="unreachable"):
        etcoop.linearize("paper", state=[3.0, 0.0, 0.0, 0.0, 0.0, 0.0])
