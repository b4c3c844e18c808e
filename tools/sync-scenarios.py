#!/usr/bin/env python3
"""Regenerate the built-in scenarios derived from scenarios/paper.toml.

The Case presets of `etcoop compare paper` are paper.toml with one or two sections replaced
(controller kind, trigger, network); this script writes them from paper.toml so they never drift
from it. Run it after editing paper.toml:

    python3 tools/sync-scenarios.py          # rewrite the derived files
    python3 tools/sync-scenarios.py --check  # exit 1 if a file is out of date

The test `builtins_spell_out_the_compared_runs` (crates/etcoop/tests/compare.rs) checks that each
derived file gives the same metrics as the corresponding run of `etcoop compare paper`.
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
SCEN = ROOT / "scenarios"
PAPER = (SCEN / "paper.toml").read_text()

LYAPUNOV_NOTE = "# The trigger is the proposed rule of paper.toml with the same parameters."


def section(text, name):
    """(start, end) of a top-level `[name]` section (up to the next top-level header or EOF),
    including the comment block directly above it."""
    m = re.search(rf"^\[{re.escape(name)}\]\n", text, re.M)
    if not m:
        raise SystemExit(f"paper.toml has no [{name}]")
    start = m.start()
    # Include the comment lines directly above.
    lines = text[:start].split("\n")
    k = len(lines) - 1
    while k > 0 and lines[k - 1].startswith("#"):
        k -= 1
    start = len("\n".join(lines[:k])) + (1 if k > 0 else 0)
    nxt = re.search(r"^(# .*\n)*\[[a-z_]+\]\n", text[m.end():], re.M)
    end = m.end() + nxt.start() if nxt else len(text)
    return start, end


def replace_section(text, name, new):
    s, e = section(text, name)
    return text[:s] + new.rstrip("\n") + "\n\n" + text[e:].lstrip("\n")


def set_controller_kind(text, kind, comment):
    s, e = section(text, "controller")
    block = text[s:e]
    body = block[block.index("[controller]"):]
    body = re.sub(r'^kind = "[a-z-]+"', f'kind = "{kind}"', body, count=1, flags=re.M)
    return text[:s] + comment.rstrip("\n") + "\n" + body + text[e:]


def header(name, description, lines):
    body = PAPER[PAPER.index("gravity ="):]
    head = PAPER[: PAPER.index("name =")]
    notes = "".join(f"# {l}\n" for l in lines)
    return body, head + notes + f'name = "{name}"\ndescription = "{description}"\n'


TT = '# Time-triggered: every sample is transmitted (N_TT = 628).\n[trigger]\nkind = "tt"\n'
SMC_CTRL = (
    "# ET-SMC with the controller's defaults (the paper prints c_i = diag(150), K_i = diag(5), beta_i = 0.5,\n"
    "# k_fp = 0.1, k_fi = 20; the defaults and any change are in crates/etcoop-sim/src/controllers/et_smc.rs\n"
    "# and docs/theory.md). It takes its model from [belief] like every controller. Only `kind` is set so\n"
    "# this file and `etcoop compare` stay identical.\n"
    '[controller]\nkind = "et-smc"\n'
)
SMC_TRIG = (
    "# Kumari et al.'s state-error rule, sigma_i = rho beta / L (paper: rho = 0.1, beta = 0.5, L = 0.5).\n"
    '[trigger]\nkind = "state-error"\nrho = 0.1\nbeta = 0.5\nlipschitz = 0.5\n'
)
AC_CTRL = (
    "# ET-AC with the controller's defaults (crates/etcoop-sim/src/controllers/et_ac.rs): the shared\n"
    "# regressor and adaptation law, lambda = c2 + delta c1 and K = c3 + damping_max of paper.toml's\n"
    "# proposed law (the paper prints no ET-AC gains; docs/theory.md). Only `kind` is set.\n"
    '[controller]\nkind = "et-ac"\n'
)
AC_TRIG = (
    "# Xing's switching threshold (chosen here, the paper prints none): relative |e_m,j| >= 0.1 |tau_j| + 0.5 N m\n"
    "# while |tau_j| < 20 N m (about the mean joint torque of the task), fixed |e_m,j| >= 2 N m above.\n"
    '[trigger]\nkind = "switching"\ndelta = 0.1\nm1 = 0.5\nm2 = 2.0\nlevel = 20.0\n'
)
GAINS_CTRL = """# Literal gains: c3 = 8.5, kappa = 81 (no damping cap), joint weighting eta e3, lumped regressor Phi = I,
# Lambda_hat(0) = 0, Omega = 6500 (plain gradient, no prediction term) with a bound large enough never to act.
[controller]
kind = "proposed"
c1 = [0.1, 0.1, 0.1]
c2 = [30.0, 30.0, 30.0]
c3 = 8.5
kappa = 81.0
damping_max = 1e12
delta = 50.0
weighting = "joint"
regressor = "lumped"
initial_estimate = "zero"
model_error = 0.0
adaptation = { gain = 6500.0, prediction = 0.0, bound = 1e9 }
force = { kfp = 0.1, kfi = 20.0, enabled = true }
sr_inverse = { lambda_plus = 0.02, lambda_minus = 0.005, damping = 1e-4 }
"""
DROP_NET = (
    "# Bernoulli frame loss 0.4 on the controller->actuator channel (no retransmission).\n"
    '[network]\nkind = "bernoulli"\nloss_prob = 0.4\n'
)
WLAN_NET = """# Controller -> actuator over the 802.11b WLAN (TrueTime defaults for every omitted field).
[network]
kind = "wlan"
loss_prob = 0.0                 # random loss per transmission attempt (the paper's drop probability)
controller_pos = [0.0, 0.0]     # m, node 0
actuator_pos = [5.0, 0.0]       # m, node 1

# TrueTime interference node (node 2): every 1 ms, with probability bw_share, an 80-bit broadcast.
[[network.interferers]]
position = [2.5, 2.0]           # m
bw_share = 0.2
period = 1e-3                   # s
bits = 80
"""


def derived():
    out = {}

    def make(name, desc, notes, fn):
        body, head = header(name, desc, notes)
        out[name] = head + fn(body)

    gen = "GENERATED from scenarios/paper.toml by tools/sync-scenarios.py (do not edit by hand)."
    make("paper-tt-ab", "Case 1: TT-AB (traditional adaptive backstepping, time-triggered)",
         [gen, "Case 1 of `etcoop compare paper`: paper.toml with kind = \"ab\" (k1 = c2, k2 = c3) and time triggering."],
         lambda b: replace_section(set_controller_kind(b, "ab",
             "# Traditional adaptive backstepping with the shared gains of paper.toml (k1 = c2, k2 = c3; fairness rule)."),
             "trigger", TT))
    make("paper-tt-auab", "Case 1: TT-AUAB (state-augmented adaptive backstepping, time-triggered)",
         [gen, "Case 1 of `etcoop compare paper`: paper.toml with kind = \"auab\" and time triggering."],
         lambda b: replace_section(set_controller_kind(b, "auab",
             "# State-augmented adaptive backstepping with the shared gains of paper.toml (fairness rule)."),
             "trigger", TT))
    make("paper-et-ab", "Case 2: ET-AB (AB with the proposed Lyapunov rule)",
         [gen, "Case 2 of `etcoop compare paper`: paper.toml with kind = \"ab\"; the trigger is the proposed rule with the same parameters."],
         lambda b: set_controller_kind(b, "ab",
             "# Traditional adaptive backstepping with the shared gains of paper.toml (k1 = c2, k2 = c3; fairness rule)."))
    make("paper-et-auab", "Case 2: ET-AUAB (AUAB with the proposed Lyapunov rule)",
         [gen, "Case 2 of `etcoop compare paper`: paper.toml with kind = \"auab\"; the trigger is the proposed rule with the same parameters."],
         lambda b: set_controller_kind(b, "auab",
             "# State-augmented adaptive backstepping with the shared gains of paper.toml (fairness rule)."))
    make("paper-drop40", "Case 2: the proposed law with Bernoulli packet drop 0.4 (seeded)",
         [gen, "Case 2 of `etcoop compare paper`: paper.toml with 40 % Bernoulli packet loss on the controller-actuator channel."],
         lambda b: replace_section(b, "network", DROP_NET))
    make("paper-et-smc", "Case 3: ET-SMC (Kumari et al.) with its state-error rule, paper gains",
         [gen, "Case 3 of `etcoop compare paper`: joint-space sliding-mode control at events (paper gains)."],
         lambda b: replace_section(replace_section(b, "controller", SMC_CTRL), "trigger", SMC_TRIG))
    make("paper-et-ac", "Case 3: ET-AC (Xing et al.) with the switching threshold (thresholds chosen here)",
         [gen, "Case 3 of `etcoop compare paper`: object-space adaptive control with Xing's switching threshold.",
          "The paper prints no gains for ET-AC: the controller's defaults and the thresholds below are ours (docs/compare.md)."],
         lambda b: replace_section(replace_section(b, "controller", AC_CTRL), "trigger", AC_TRIG))
    make("paper-gains", "the proposed law with the paper's literal gains (diverges on this plant)",
         [gen, "The proposed law with the paper's printed gains, read literally (theory §11 shows they do not",
          "stabilise this plant at dt = 0.01 s; `etcoop run paper-gains` reports the divergence)."],
         lambda b: replace_section(b, "controller", GAINS_CTRL))
    make("paper-wlan",
         "The paper scenario with the controller->actuator frames over TrueTime's 802.11b WLAN and one interference node (BWshare 0.2)",
         [gen, "The paper's Case 2 network setup. The torque frames (controller = node 0 -> actuator = node 1) go over",
          "TrueTime's IEEE 802.11b CSMA/CA model with its defaults (800 kbit/s, 272-bit minimum frame, 20 dBm,",
          "-48 dBm threshold, path loss P/(d+1)^3.5, slot 20 us, DIFS 50 us, CW 31..1023, retry limit 5, 3 % error-coding",
          "threshold) and one interference node sending an 80-bit broadcast every 1 ms with probability BWshare = 0.2.",
          "Packet-drop probability: `--set network.loss_prob=0.4` (the paper's Fig 10). Format: docs/network.md."],
         lambda b: replace_section(b, "network", WLAN_NET))
    return out


def main():
    check = "--check" in sys.argv
    stale = []
    for name, text in derived().items():
        p = SCEN / f"{name}.toml"
        if p.exists() and p.read_text() == text:
            continue
        stale.append(name)
        if not check:
            p.write_text(text)
    if check and stale:
        print("out of date: " + ", ".join(stale) + " (run python3 tools/sync-scenarios.py)")
        sys.exit(1)
    if not check:
        print("wrote: " + (", ".join(stale) if stale else "nothing (all up to date)"))


if __name__ == "__main__":
    main()
