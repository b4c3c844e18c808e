"""``etcoop.linearize``: the closed chain linearised on its minimal coordinates.

The model is ``δẋ = A δx + B δτ``, ``y = C x + D τ`` about an operating point ``(x₀, τ₀)``:

* coordinates ``ξ``: the chain's DOF, ``(p_x, p_z, φ)`` for planar three-joint arms,
  ``(p_x, p_z, φ, ϱ)`` for the 3-D SCORBOT chain (``R_o = R_y(−φ) R_x(ϱ)``, docs/theory.md §13);
* state ``x = (ξ, ξ̇)``, input ``u = τ`` (all joint torques, arm after arm, the trace's ``tau``
  columns), output ``y = ξ`` (``C = [I 0]``, ``D = 0``);
* ``A``, ``B`` by central differences of the plant's exact constrained dynamics projected on
  ``ξ`` (inverse kinematics for each perturbed ``ξ``), checked against twice the step
  (``accuracy``).

docs/python.md ("Linearisation") documents it.
"""
from __future__ import annotations

from typing import Any, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _etcoop

__all__ = ["LinearModel", "linearize"]


class LinearModel:
    """A linear model of the closed chain about one operating point (see :func:`linearize`).

    Attributes: ``A`` (2m × 2m), ``B`` (2m × Σn), ``C`` (m × 2m), ``D`` (m × Σn) numpy arrays;
    ``coordinates`` (the m names), ``states`` (``coordinates`` then ``<name>_dot``), ``inputs``
    (``tau1_1`` …), ``outputs`` (= ``coordinates``); the operating point ``t``, ``x0``, ``u0``
    (the held torque) and ``xdot0`` (``f(x₀, τ₀)``: zero at an equilibrium); ``step`` and
    ``accuracy`` (``max|J_h − J_2h| / max|J_h|`` over ``A`` and ``B``).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    coordinates: List[str]
    states: List[str]
    inputs: List[str]
    outputs: List[str]
    t: float
    x0: np.ndarray
    u0: np.ndarray
    xdot0: np.ndarray
    step: float
    accuracy: float

    def __init__(self, d: Mapping[str, Any]) -> None:
        self.A = np.asarray(d["A"], dtype=float)
        self.B = np.asarray(d["B"], dtype=float)
        self.C = np.asarray(d["C"], dtype=float)
        self.D = np.asarray(d["D"], dtype=float)
        self.coordinates = list(d["coordinates"])
        self.states = list(d["states"])
        self.inputs = list(d["inputs"])
        self.outputs = list(d["outputs"])
        self.t = float(d["t"])
        self.x0 = np.asarray(d["x0"], dtype=float)
        self.u0 = np.asarray(d["u0"], dtype=float)
        self.xdot0 = np.asarray(d["xdot0"], dtype=float)
        self.step = float(d["step"])
        self.accuracy = float(d["accuracy"])

    def poles(self) -> np.ndarray:
        """The eigenvalues of ``A`` (complex), sorted by decreasing real part."""
        ev = np.linalg.eigvals(self.A)
        return ev[np.lexsort((-ev.imag, -ev.real))]

    def unstable_poles(self, tol: float = 1e-6) -> np.ndarray:
        """The poles with a real part above ``tol`` (1/s)."""
        p = self.poles()
        return p[p.real > tol]

    def to_control(self) -> Any:
        """The model as a ``control.StateSpace`` (python-control), with the state, input and
        output names. Raises ``ImportError`` when python-control is not installed."""
        try:
            import control  # type: ignore[import-not-found]
        except ImportError as e:
            raise ImportError(
                "LinearModel.to_control() needs python-control: pip install control "
                "(or pip install 'etcoop[control]')"
            ) from e
        return control.ss(
            self.A,
            self.B,
            self.C,
            self.D,
            states=list(self.states),
            inputs=list(self.inputs),
            outputs=list(self.outputs),
        )

    def simulate(self, dx0: Sequence[float], times: Sequence[float]) -> np.ndarray:
        """The linear response ``δx(t) = exp(A t) δx₀`` at ``times`` (rows), without a
        torque change (``δτ = 0``)."""
        dx = np.asarray(dx0, dtype=float)
        if dx.shape != (self.A.shape[0],):
            raise ValueError(
                f"dx0: expected {self.A.shape[0]} values ({self.states}), got shape {dx.shape}"
            )
        w, v = np.linalg.eig(self.A)
        c = np.linalg.solve(v, dx.astype(complex))
        ts = np.asarray(times, dtype=float)
        out = np.real((v[None, :, :] * (np.exp(np.outer(ts, w)) * c)[:, None, :]).sum(axis=2))
        return out

    def __repr__(self) -> str:
        unstable = ", ".join(f"{p.real:.3f}" for p in self.unstable_poles())
        return (
            f"LinearModel(t={self.t:g}, coordinates={self.coordinates}, "
            f"inputs={len(self.inputs)}, unstable poles=[{unstable}], "
            f"accuracy={self.accuracy:.1e})"
        )


def linearize(
    scenario: Union[str, Any],
    t: float = 0.0,
    state: Optional[Sequence[float]] = None,
    set: Union[Mapping[str, Any], Sequence[str], None] = None,
    torque: Optional[Sequence[float]] = None,
    step: float = 1e-5,
) -> LinearModel:
    """Linearise the scenario's closed chain about its state at time ``t`` under the held
    torque, on the chain's minimal coordinates.

    The scenario runs (its own controller, trigger and network) to ``t`` (the first sample at
    or after it); the operating point is the plant state there and the torque the actuator
    holds after that sample (``τ(t⁺)``). ``state`` (the ``2m`` values of ``x = (ξ, ξ̇)``)
    replaces the simulated state, ``torque`` (Σn values) the held torque. ``step`` is the
    central-difference step. Raises ``ValueError`` for bad arguments, :class:`ScenarioError`
    for a bad scenario and :class:`SimulationError` when the run stops before ``t`` or the
    state is not one the chart describes.

    Example: the 3-D chain's sway pole under the gravity-holding torque::

        hold = {"controller.kind": "gravity-compensation",
                "arms.0.effort_limits": [50, 50, 50, 20, 20],
                "arms.1.effort_limits": [50, 50, 50, 20, 20]}
        lin = etcoop.linearize("paper-3d-passive", t=0.0, set=hold)
        lin.unstable_poles()      # array([6.0506+0.j])
    """
    d = _etcoop.linearize(scenario, float(t), state, torque, set, float(step))
    return LinearModel(d)

