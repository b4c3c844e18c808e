#!/usr/bin/env python3
"""Interleaved A/B of whole-process CPU time (user + system, `os.wait4`) of two or more etcoop
binaries running the same command: each round runs every binary once, in turn, so machine noise
hits them alike. Prints the minimum, lower quartile and median per binary.

Usage:
    python3 tools/mujoco-bench/ab.py --bin old=/tmp/etcoop-main --bin new=target/release/etcoop \
        [--rounds 40] -- run paper-passive --set duration=6.28 --set plant.min_sigma=1e-9 --no-plot --out /tmp/ab
"""
import argparse
import os
import statistics
import subprocess


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", action="append", required=True, help="NAME=PATH (two or more)")
    p.add_argument("--rounds", type=int, default=40)
    p.add_argument("args", nargs=argparse.REMAINDER, help="-- then the etcoop arguments")
    a = p.parse_args()
    args = a.args[1:] if a.args[:1] == ["--"] else a.args
    bins = [b.split("=", 1) for b in a.bin]
    res = {n: [] for n, _ in bins}
    for _ in range(a.rounds):
        for n, path in bins:
            pr = subprocess.Popen([path] + args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            _, status, ru = os.wait4(pr.pid, 0)
            if status != 0:
                raise SystemExit(f"{n} failed: {[path] + args}")
            res[n].append((ru.ru_utime + ru.ru_stime) * 1e3)
    for n, _ in bins:
        v = sorted(res[n])
        print(f"{n}: min {v[0]:.2f} ms, q1 {v[len(v) // 4]:.2f} ms, median {statistics.median(v):.2f} ms CPU over {a.rounds} runs")


if __name__ == "__main__":
    main()
