"""A controller and a trigger written in Python, run inside the Rust loop.

The controller is a PD on the object pose with feedforward, distributed to the two arms by the
grasp map's pseudo-inverse (so it squeezes nothing), plus each arm's gravity and Coriolis
torques from ``etcoop.Model``. The trigger sends a new torque only when it differs from the
held one by more than a threshold. The loop is stepped by hand to show the state access.

    python examples/python/custom_controller.py
"""
# %% Setup
from __future__ import annotations

import argparse
from typing import Optional

import numpy as np

import etcoop

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--threshold", type=float, default=1.0, help="trigger threshold, N·m")
args, _ = parser.parse_known_args()


# %% The blocks
class ObjectPD:
    """w = M_o ẍ_d + K_p e + K_d ė + G_o; F = W⁺ w; τ_i = G_i + C_i q̇_i + J_iᵀ F_i."""

    name = "python-object-pd"

    def __init__(self, model: etcoop.Model, kp=(8000.0, 8000.0, 1000.0), kd=(400.0, 400.0, 40.0)):
        self.model = model
        self.kp, self.kd = np.asarray(kp), np.asarray(kd)
        self.Mo = np.diag([model.object_mass, model.object_mass, model.object_inertia])
        self.Go = model.gravity_wrench()

    def update(self, m: etcoop.Measurement, r: Optional[etcoop.Reference]) -> np.ndarray:
        if r is None:
            raise ValueError("ObjectPD tracks a reference: the scenario needs a [reference]")
        w = self.Mo @ r.a + self.kp * (r.x - m.xo) + self.kd * (r.v - m.xod) + self.Go
        F = np.linalg.pinv(self.model.grasp_map(m.xo)) @ w
        tau, o = [], 0
        for i, n in enumerate(self.model.dofs):
            q, qd = m.q[o:o + n], m.qd[o:o + n]
            d = self.model.dynamics(i + 1, q, qd)
            tau.append(d["G"] + d["C"] @ qd + d["J"].T @ F[3 * i:3 * i + 3])
            o += n
        return np.concatenate(tau)


class Threshold:
    """Send when some joint's torque differs from the held one by at least ``m`` N·m."""

    def __init__(self, m: float):
        self.m = m
        self.name = f"python-threshold({m})"

    def decide(self, ctx: etcoop.TriggerContext) -> bool:
        return bool(np.max(np.abs(ctx.em)) >= self.m)


# %% Step the loop by hand
model = etcoop.Model("paper")
sim = etcoop.Simulation("paper", controller=ObjectPD(model), trigger=Threshold(args.threshold))
while sim.status == "running":
    sim.run_until(sim.t + 1.0)
    e = np.hypot(*(sim.trace["epx"][-1:], sim.trace["epz"][-1:]))[0]
    print(
        f"t = {sim.t:5.2f} s  object = {np.round(sim.object_pose, 4)}  |e| = {e * 1e3:6.2f} mm  "
        f"F1 = {np.round(sim.wrenches[:3], 1)}  frames sent = {sim.comm['transmissions']}"
    )

# %% Compare with time-triggered transmission of the same controller
r = sim.result()
tt = etcoop.run("paper", set={"trigger": {"kind": "tt"}}, controller=ObjectPD(model))
for label, res in (("threshold", r), ("time-triggered", tt)):
    m = res.summary["metrics"]
    print(
        f"{label:15s} transmissions {m['transmissions']:4d}  "
        f"max |e| after 2 s (m, m, rad) = {np.round(m['max_error_after_window'], 5)}"
    )
