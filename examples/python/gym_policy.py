"""A scripted transmit policy against a fixed-period one on ``etcoop.gym.TransmissionEnv``.

The agent decides at every sample of the paper's scenario whether the controller's command is
transmitted; the reward is −(tracking-error cost + λ·transmission). Two scripted policies, no
training:

* **fixed**: transmit every ``--period`` samples (a slower time-triggered loop);
* **band**: transmit when the torque error ``‖e_m‖`` the hold causes leaves a band, or when
  the tracking error does, or after ``--max-hold`` s without an event.

Both run on the same seed; the returns, transmissions and error costs are printed. Needs
gymnasium (``pip install gymnasium``)::

    python examples/python/gym_policy.py [--duration 6.28] [--lam 20]
"""
from __future__ import annotations

import argparse
from typing import Callable, Dict

import numpy as np

from etcoop.gym import OBSERVATION, TransmissionEnv

EM = OBSERVATION.index("em_norm")
SINCE = OBSERVATION.index("since_event")

Policy = Callable[[np.ndarray, int], int]


def episode(env: TransmissionEnv, policy: Policy, seed: int) -> Dict[str, float]:
    obs, _ = env.reset(seed=seed)
    total = cost = 0.0
    sent = 0
    k = 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs, k))
        total += reward
        cost += info["error_cost"]
        sent += int(info["transmitted"])
        k += 1
        if terminated or truncated:
            return {"return": total, "transmissions": sent, "error_cost": cost, "decisions": k}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--duration", type=float, default=None, help="s (default: the scenario's)")
    ap.add_argument("--lam", type=float, default=20.0, help="cost of one transmission")
    ap.add_argument("--period", type=int, default=4, help="fixed policy: samples between frames")
    ap.add_argument("--band", type=float, default=2.0, help="band policy: ‖e_m‖ limit, N·m")
    ap.add_argument("--error-band", type=float, default=0.05, help="band policy: pose error, m/rad")
    ap.add_argument("--max-hold", type=float, default=0.2, help="band policy: longest hold, s")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()

    sets = {} if args.duration is None else {"duration": args.duration}
    env = TransmissionEnv(args.scenario, set=sets, lam=args.lam)

    def fixed(obs: np.ndarray, k: int) -> int:
        return int(k % args.period == 0)

    def band(obs: np.ndarray, k: int) -> int:
        out = obs[EM] > args.band or np.abs(obs[:3]).max() > args.error_band
        return int(out or obs[SINCE] + env.sample_time > args.max_hold + 1e-9)

    results = {"band": episode(env, band, args.seed), "fixed": episode(env, fixed, args.seed)}
    env.close()
    print(f"{args.scenario}, {results['band']['decisions']} decisions, lambda = {args.lam}")
    for name, r in results.items():
        print(
            f"{name}: {r['return']:.1f} return ({r['transmissions']} transmissions, "
            f"error cost {r['error_cost']:.1f})"
        )
    gain = results["band"]["return"] - results["fixed"]["return"]
    print(f"the band policy {'beats' if gain > 0 else 'does not beat'} the fixed period by {gain:.1f}")


if __name__ == "__main__":
    main()
