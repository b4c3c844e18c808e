"""Reproduce the paper's Fig. 4 (Case 1): the object's path under the proposed event-triggered
law, TT-AB and TT-AUAB against the lemniscate, and the transmissions each needs.

Notebook-style: run it whole (``python examples/python/paper_figure.py --out out/fig4``) or
cell by cell (``# %%`` cells, e.g. in VS Code or Jupyter with jupytext). Needs matplotlib for
the figure (``pip install matplotlib``); without it the numbers are still printed and saved.
"""
# %% Setup
from __future__ import annotations

import argparse
import json
import os

import numpy as np

import etcoop

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--out", default="out/paper_figure", help="output directory")
args, _ = parser.parse_known_args()
os.makedirs(args.out, exist_ok=True)

# %% The three runs of Case 1 (the built-ins spell out the overrides of `etcoop compare`)
runs = {
    "proposed (ET)": etcoop.run("paper"),
    "TT-AB": etcoop.run("paper-tt-ab"),
    "TT-AUAB": etcoop.run("paper-tt-auab"),
}
for label, r in runs.items():
    assert not r.diverged, (label, r.summary["divergence_reason"])

# %% The numbers behind the figure
rows = []
for label, r in runs.items():
    m = r.summary["metrics"]
    rows.append(
        {
            "run": label,
            "transmissions": m["transmissions"],
            "bandwidth_saving": m["bandwidth_saving"],
            "iav_error": m["iav_error"],
            "max_error_after_window": m["max_error_after_window"],
        }
    )
    print(
        f"{label:14s} N = {m['transmissions']:4d} of {m['transmissions_tt']}  "
        f"IAV(e_px, e_pz, e_phi) = {np.round(m['iav_error'], 5)}  "
        f"max |e| after 2 s = {np.round(m['max_error_after_window'], 5)}"
    )
with open(os.path.join(args.out, "case1.json"), "w") as f:
    json.dump(rows, f, indent=2)

# %% Fig. 4: the object path in the x-z plane
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: skipping the figure (pip install matplotlib)")
else:
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    ref = runs["proposed (ET)"].trace
    ax.plot(ref["pxd"], ref["pzd"], "k--", lw=1.2, label="reference (lemniscate)")
    for (label, r), style in zip(runs.items(), ["-", "-.", ":"]):
        ax.plot(r.trace["px"], r.trace["pz"], style, lw=1.5, label=label)
    ax.set_xlabel("$p_x$ (m)")
    ax.set_ylabel("$p_z$ (m)")
    ax.set_title("Case 1: object path (cf. the paper's Fig. 4)")
    ax.axis("equal")
    ax.legend(fontsize=8)
    for label, r in runs.items():
        t = r.trace
        ax2.plot(t["t"], np.hypot(t["epx"], t["epz"]) * 1e3, lw=1.2, label=label)
    ax2.set_yscale("log")
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("position error (mm)")
    ax2.set_title("tracking error (cf. Fig. 5)")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    path = os.path.join(args.out, "case1_path.png")
    fig.savefig(path, dpi=120)
    print("wrote", path)
