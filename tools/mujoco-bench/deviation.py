#!/usr/bin/env python3
"""Deviation of an etcoop run from a reference run of the same scenario (the speed lever
"larger/adaptive step between ZOH instants", docs/benchmarks.md): both traces are written by
the CLI and compared column by column. Prints the largest |difference| of the object position
(`px`, `pz` planar; `px`, `py`, `pz` spatial) in m, of `phi` in rad, of the joint angles `q*` in
rad, the largest grasp residual of the candidate, and, with --metrics, the relative differences of
the summary's closed-loop metrics.

Usage:
    python3 tools/mujoco-bench/deviation.py --etcoop target/release/etcoop --scenario paper-passive \
        --ref "plant_step=0.001" --cand "plant_step=0.01,plant.integrator=dopri5,plant.tolerance=1e-10" \
        [--set duration=6.28] [--metrics]
"""
import argparse
import csv
import json
import os
import subprocess
import tempfile


def run(exe, scenario, sets, out):
    args = [exe, "run", scenario, "--no-plot", "--no-wall-time", "--out", out]
    for s in sets:
        args += ["--set", s]
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(out, "trace.csv")) as f:
        rows = list(csv.reader(f))
    names = rows[0]
    cols = {n: [float(r[i]) for r in rows[1:]] for i, n in enumerate(names)}
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    return cols, summary


def flat(d, prefix=""):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(flat(v, prefix + k + "."))
        elif isinstance(v, list):
            out.update(flat({str(i): x for i, x in enumerate(v)}, prefix + k + "."))
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out[prefix + k] = v
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--etcoop", required=True)
    p.add_argument("--scenario", required=True)
    p.add_argument("--ref", default="")
    p.add_argument("--cand", required=True)
    p.add_argument("--set", action="append", default=[])
    p.add_argument("--metrics", action="store_true")
    a = p.parse_args()
    split = lambda s: [x for x in s.split(",") if x]
    d = tempfile.mkdtemp(prefix="etcoop-dev-")
    r, rs = run(a.etcoop, a.scenario, a.set + split(a.ref), os.path.join(d, "ref"))
    c, cs = run(a.etcoop, a.scenario, a.set + split(a.cand), os.path.join(d, "cand"))
    assert len(r["t"]) == len(c["t"]), "different row counts"
    pos = [n for n in ("px", "py", "pz") if n in r]
    dpos = max(max(abs(x - y) for x, y in zip(r[n], c[n])) for n in pos)
    dphi = max(abs(x - y) for x, y in zip(r["phi"], c["phi"]))
    qs = [n for n in r if n.startswith("q") and n[1:2].isdigit()]
    dq = max(max(abs(x - y) for x, y in zip(r[n], c[n])) for n in qs)
    print(f"{a.scenario} {' '.join(a.set)} | ref [{a.ref}] vs cand [{a.cand}]")
    print(f"  max |d pos| {dpos:.3e} m, max |d phi| {dphi:.3e} rad, max |d q| {dq:.3e} rad, "
          f"cand residual max {max(c['residual']):.3e} m, cand plant_steps {cs.get('plant_steps')} (ref {rs.get('plant_steps')})")
    if a.metrics:
        fr, fc = flat(rs), flat(cs)
        worst = 0.0
        for k in sorted(fr):
            if k in fc and k not in ("plant_step_s", "plant_steps", "wall_time_s"):
                x, y = fr[k], fc[k]
                rel = abs(x - y) / abs(x) if x != 0 else abs(y)
                if rel > 0:
                    print(f"    {k}: {x} -> {y} (rel {rel:.2e})")
                worst = max(worst, rel)
        print(f"  largest relative metric difference {worst:.3e}")


if __name__ == "__main__":
    main()
