#!/usr/bin/env python3
"""MuJoCo reference for the speed target: the paper's planar closed chain (two 3R
SCORBOT-based arms welded to the 5 kg bar, zero torque, g = 9.8) stepped with MuJoCo's RK4 at
1 ms for the full 6.28 s (6280 steps), as etcoop's passive `paper` run does.

The chain is built from the same numbers as etcoop's `paper` preset: links (0.221, 0.221, 0.145) m,
masses (1.5, 1.2, 0.5) kg, centre of mass mid-link, rod inertia m l^2/12 about the joint-normal
axis (the other two axes get half of it; planar motion never excites them), armature
Ge^2 Im = (127.1^2, 127.1^2, 65.5^2) * 1e-6 kg m^2, hinge axes -y (angles from +x towards +z),
the bar (5 kg, I = 0.1 kg m^2) on a planar joint (slide x, slide z, hinge -y), each tool welded
to its end of the bar (equality weld, solref 0.002 1). Initial joint angles: etcoop's IK of the
start pose, passed on the command line (`etcoop dynamics` prints them; defaults below are the
`paper` values).

Usage:
    python3 tools/mujoco-bench/passive_chain.py [--steps 6280] [--repeat 5]
Prints the stepping time of each repeat (wall: time.perf_counter; CPU: time.process_time, around
the mj_step loop only, after model compilation; the interpreter's start and `import mujoco` are
not counted) and the best CPU time. On a loaded machine compare CPU times.
"""
import argparse
import math
import time

import mujoco
import numpy as np

L = (0.221, 0.221, 0.145)
MASS = (1.5, 1.2, 0.5)
GEAR = (127.1, 127.1, 65.5)
IM = 1.0e-6


def arm_xml(name, base_x):
    parts = []
    depth = 0
    for j, (l, m, ge) in enumerate(zip(L, MASS, GEAR)):
        i = m * l * l / 12.0
        pos = f"{base_x} 0 0" if j == 0 else f"{L[j - 1]} 0 0"
        parts.append(
            f'<body name="{name}_l{j + 1}" pos="{pos}">'
            f'<joint name="{name}_j{j + 1}" type="hinge" axis="0 -1 0" armature="{ge * ge * IM}" damping="0"/>'
            f'<inertial pos="{l / 2} 0 0" mass="{m}" diaginertia="{i / 2} {i} {i / 2}"/>'
        )
        depth += 1
    parts.append(f'<site name="{name}_tool" pos="{L[2]} 0 0"/>')
    parts.append("</body>" * depth)
    return "".join(parts)


def model_xml():
    io = 0.1
    return f"""<mujoco model="paper-passive">
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.8"/>
  <worldbody>
    {arm_xml("a1", -1.0)}
    {arm_xml("a2", 1.2)}
    <body name="bar" pos="0 0 0">
      <joint name="bx" type="slide" axis="1 0 0"/>
      <joint name="bz" type="slide" axis="0 0 1"/>
      <joint name="bphi" type="hinge" axis="0 -1 0"/>
      <inertial pos="0 0 0" mass="5" diaginertia="{io / 2} {io} {io / 2}"/>
      <site name="bar_left" pos="-0.75 0 0"/>
      <site name="bar_right" pos="0.75 0 0" euler="0 0 180"/>
    </body>
  </worldbody>
  <equality>
    <weld site1="a1_tool" site2="bar_left" solref="0.002 1"/>
    <weld site1="a2_tool" site2="bar_right" solref="0.002 1"/>
  </equality>
</mujoco>"""


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=6280)
    p.add_argument("--repeat", type=int, default=5)
    # etcoop's IK of x_o(0) = (0.15, 0.10, 0) for the `paper` preset (elbow down, both arms).
    p.add_argument("--q", type=float, nargs=6, default=None)
    args = p.parse_args()
    m = mujoco.MjModel.from_xml_string(model_xml())
    d = mujoco.MjData(m)
    q0 = args.q
    if q0 is None:
        q0 = ik_paper()
    best = math.inf
    for r in range(args.repeat):
        mujoco.mj_resetData(m, d)
        d.qpos[:6] = q0
        d.qpos[6:9] = [0.15, 0.10, 0.0]
        mujoco.mj_forward(m, d)
        t0 = time.perf_counter()
        c0 = time.process_time()
        for _ in range(args.steps):
            mujoco.mj_step(m, d)
        dt = time.perf_counter() - t0
        dc = time.process_time() - c0
        best = min(best, dc)
        print(f"repeat {r}: {args.steps} RK4 steps in {dt * 1e3:.1f} ms wall, {dc * 1e3:.1f} ms CPU; bar at ({d.qpos[6]:.4f}, {d.qpos[7]:.4f}, {d.qpos[8]:.4f})")
    print(f"best CPU: {best * 1e3:.1f} ms ({best / args.steps * 1e6:.2f} us per step), mujoco {mujoco.__version__}")


def ik_paper():
    """Closed-form 3R IK of the paper start pose (elbow down), as etcoop's planar IK."""
    out = []
    for base, target in (((-1.0, 0.0), (-0.6, 0.1, 0.0)), ((1.2, 0.0), (0.9, 0.1, math.pi))):
        l1, l2, l3 = L
        wx = target[0] - l3 * math.cos(target[2]) - base[0]
        wz = target[1] - l3 * math.sin(target[2]) - base[1]
        c = (wx * wx + wz * wz - l1 * l1 - l2 * l2) / (2 * l1 * l2)
        best = None
        for b in (math.acos(c), -math.acos(c)):
            th1 = math.atan2(wz, wx) - math.atan2(l2 * math.sin(b), l1 + l2 * math.cos(b))
            ez = base[1] + l1 * math.sin(th1)
            if best is None or ez < best[2]:
                best = (th1, b, ez)
        th1, b, _ = best
        wrap = lambda a: (a + math.pi) % (2 * math.pi) - math.pi
        out += [wrap(th1), wrap(b), wrap(target[2] - th1 - b)]
    return out


if __name__ == "__main__":
    main()
