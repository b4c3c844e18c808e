#!/usr/bin/env python3
"""Speed ratio against MuJoCo, measured in one run: etcoop's full 6.28 s passive run of the planar
`paper` chain (whole process: start, scenario load and compile, simulation, trace.csv and
summary.json written; `--no-plot`) against MuJoCo stepping the same chain with RK4 at 1 ms
(passive_chain.py's model; the stepping loop only, after compilation). Both are timed in CPU time
(user + system), alternating, `--rounds` times each; the medians and their ratio are printed.

Usage:
    python3 tools/mujoco-bench/ratio.py --etcoop target/release/etcoop [--rounds 9] [--plant-step 0.001]
        (without --plant-step: the scenario's default step policy, 2.5 ms for this run)
        [--set plant.integrator=dopri5 --set plant.tolerance=1e-6]
"""
import argparse
import os
import statistics
import subprocess
import tempfile
import time

import mujoco

import passive_chain


def etcoop_cpu(exe, step, out, extra):
    args = [exe, "run", "paper-passive", "--set", "duration=6.28", "--set", "plant.min_sigma=1e-9",
            "--no-plot", "--out", out]
    if step:
        args += ["--set", f"plant_step={step}"]
    for s in extra:
        args += ["--set", s]
    p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, ru = os.wait4(p.pid, 0)
    if status != 0:
        raise SystemExit(f"etcoop failed: {args}")
    return ru.ru_utime + ru.ru_stime


def mujoco_cpu(m, d, q0, steps):
    mujoco.mj_resetData(m, d)
    d.qpos[:6] = q0
    d.qpos[6:9] = [0.15, 0.10, 0.0]
    mujoco.mj_forward(m, d)
    c0 = time.process_time()
    for _ in range(steps):
        mujoco.mj_step(m, d)
    return time.process_time() - c0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--etcoop", required=True)
    p.add_argument("--rounds", type=int, default=9)
    p.add_argument("--plant-step", default="", help="etcoop's plant_step, s (default: the scenario's step policy)")
    p.add_argument("--set", action="append", default=[], help="more etcoop --set KEY=VALUE (e.g. plant.integrator=dopri5)")
    args = p.parse_args()
    m = mujoco.MjModel.from_xml_string(passive_chain.model_xml())
    d = mujoco.MjData(m)
    q0 = passive_chain.ik_paper()
    out = tempfile.mkdtemp(prefix="etcoop-ratio-")
    e, j = [], []
    for _ in range(args.rounds):
        e.append(etcoop_cpu(args.etcoop, args.plant_step, out, args.set))
        j.append(mujoco_cpu(m, d, q0, 6280))
    me, mj = statistics.median(e), statistics.median(j)
    print(f"etcoop (plant_step {args.plant_step or 'default'} {' '.join(args.set)}, whole process): median {me * 1e3:.1f} ms CPU over {args.rounds} runs (min {min(e) * 1e3:.1f})")
    print(f"MuJoCo {mujoco.__version__} (RK4, 1 ms, 6280 steps, stepping only): median {mj * 1e3:.1f} ms CPU (min {min(j) * 1e3:.1f})")
    print(f"ratio MuJoCo / etcoop: {mj / me:.2f} (medians), {min(j) / min(e):.2f} (minima)")


if __name__ == "__main__":
    main()
