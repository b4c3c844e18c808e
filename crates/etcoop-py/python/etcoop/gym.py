"""``etcoop.gym``: a gymnasium environment where the agent is the event trigger.

At every sample of a scenario the controller computes its command as usual and the agent
decides whether it is transmitted (``TransmissionEnv``). Needs ``gymnasium`` (an optional
dependency: ``pip install gymnasium`` or ``pip install 'etcoop[gym]'``). docs/python.md
("A gymnasium environment") documents the observation, the reward and the episode.
"""
from __future__ import annotations

from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - exercised by test_gym without gymnasium
    raise ImportError(
        "etcoop.gym needs gymnasium: pip install gymnasium (or pip install 'etcoop[gym]')"
    ) from e

from . import _etcoop

__all__ = ["OBSERVATION", "TransmissionEnv"]

#: The observation's components, in order.
OBSERVATION: Tuple[str, ...] = (
    "e_px",  # m, p_x,d − p_x (reference minus measured, as the trace's epx)
    "e_pz",  # m
    "e_phi",  # rad
    "e_vx",  # m/s, ṗ_x,d − ṗ_x
    "e_vz",  # m/s
    "e_omega",  # rad/s
    "lyapunov",  # V of the controller (0 if it exposes none)
    "dissipation",  # D(e) of the controller (0 if none)
    "em_norm",  # N·m, ‖e_m‖ = ‖τ_a − τ̄‖
    "eta_e3_em",  # (η e3)ᵀ e_m, the term of V̇ a held torque adds (0 if no signals)
    "since_event",  # s since the last transmission
)


class TransmissionEnv(gymnasium.Env):  # type: ignore[misc]
    """The scenario's closed loop with the transmit decision as the action.

    ``TransmissionEnv(scenario="paper", set=None, lam=1.0, error_scale=(1e-3, 1e-3, 1e-3),
    action="transmit", threshold_max=10.0, divergence_penalty=1e4, dtype=np.float64)``

    * **action** (``action="transmit"``): ``Discrete(2)``, 1 = transmit the command computed at
      this sample, 0 = hold the last one (the first sample always transmits). With
      ``action="threshold"``: ``Box(0, threshold_max, (1,))``, transmit when ``‖e_m‖`` (N·m)
      reaches the threshold.
    * **observation**: ``Box(-inf, inf, (11,), dtype)`` with the components of
      :data:`OBSERVATION`: tracking errors, the trigger signals of the sample (``V``, ``D``,
      ``‖e_m‖``, ``(ηe3)ᵀe_m``) and the time since the last event.
    * **reward** per decision: ``−(Σ_i (e_i(t_{k+1}) / error_scale_i)² + lam · transmitted)``,
      the pose errors after the decision's sample period, so the return is ``−(error cost +
      lam · N)``; a divergence ends the episode with ``−divergence_penalty`` more.
    * **episode**: the scenario's duration (``N = duration / sample_time`` decisions), then
      ``truncated``; ``terminated`` on a divergence. ``reset(seed=s)`` runs with the scenario
      seed ``s`` (sensor noise, network losses): the same seed gives the same observations.
    """

    metadata: Dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        scenario: Union[str, Mapping[str, Any]] = "paper",
        set: Union[Mapping[str, Any], Sequence[str], None] = None,
        lam: float = 1.0,
        error_scale: Sequence[float] = (1e-3, 1e-3, 1e-3),
        action: str = "transmit",
        threshold_max: float = 10.0,
        divergence_penalty: float = 1e4,
        dtype: Any = np.float64,
    ) -> None:
        super().__init__()
        if not (np.isfinite(lam) and lam >= 0):
            raise ValueError(f"lam = {lam}: expected a finite value ≥ 0")
        scale = np.asarray(error_scale, dtype=float)
        if scale.shape != (3,) or not np.all(np.isfinite(scale)) or np.any(scale <= 0):
            raise ValueError(
                f"error_scale = {list(error_scale)}: expected 3 positive values (p_x m, p_z m, φ rad)"
            )
        if action not in ("transmit", "threshold"):
            raise ValueError(f"action = {action!r}: expected 'transmit' or 'threshold'")
        if not (np.isfinite(threshold_max) and threshold_max > 0):
            raise ValueError(f"threshold_max = {threshold_max}: expected a positive value")
        if np.dtype(dtype) not in (np.dtype(np.float32), np.dtype(np.float64)):
            raise ValueError(f"dtype = {dtype}: expected numpy.float32 or numpy.float64")
        self._core = _etcoop.TransmissionCore(scenario, set)
        self.lam = float(lam)
        self.error_scale = scale
        self.mode = action
        self.divergence_penalty = float(divergence_penalty)
        self.dtype = np.dtype(dtype)
        self.sample_time: float = self._core.sample_time
        self.duration: float = self._core.duration
        self.decisions: int = self._core.decisions
        self.observation_space = spaces.Box(
            -np.inf, np.inf, shape=(len(OBSERVATION),), dtype=self.dtype
        )
        if action == "transmit":
            self.action_space = spaces.Discrete(2)
        else:
            self.action_space = spaces.Box(
                0.0, float(threshold_max), shape=(1,), dtype=np.float64
            )
        self._last: Optional[Dict[str, Any]] = None
        self._k = 0
        self._transmissions = 0

    def _obs(self, d: Mapping[str, Any]) -> np.ndarray:
        v = list(d["errors"]) + [
            d["lyapunov"],
            d["dissipation"],
            d["em_norm"],
            d["eta_em"],
            d["since_event"],
        ]
        return np.asarray(v, dtype=self.dtype)

    def _info(self, d: Mapping[str, Any], transmitted: bool, cost: float) -> Dict[str, Any]:
        return {
            "t": float(d["t"]),
            "transmitted": transmitted,
            "transmissions": self._transmissions,
            "error_cost": cost,
            "signals": bool(d["signals"]),
        }

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None
    ) -> Tuple[np.ndarray, Dict[str, Any]]:
        super().reset(seed=seed)
        if seed is not None and seed < 0:
            raise ValueError(f"seed = {seed}: expected an integer ≥ 0")
        d = self._core.reset(None if seed is None else int(seed))
        self._last = d
        self._k = 0
        self._transmissions = 0
        return self._obs(d), self._info(d, False, 0.0)

    def _decide(self, action: Any) -> bool:
        assert self._last is not None
        if self.mode == "transmit":
            a = int(np.asarray(action).reshape(()))
            if a not in (0, 1):
                raise ValueError(f"action = {action!r}: expected 0 (hold) or 1 (transmit)")
            return a == 1
        th = np.asarray(action, dtype=float).reshape(-1)
        if th.shape != (1,) or not np.isfinite(th[0]):
            raise ValueError(f"action = {action!r}: expected one finite threshold (N·m)")
        return bool(self._last["em_norm"] >= th[0])

    def step(
        self, action: Any
    ) -> Tuple[np.ndarray, float, bool, bool, Dict[str, Any]]:
        if self._last is None or self._last.get("done"):
            raise RuntimeError("the episode is over or not started: call reset()")
        transmit = self._decide(action) or self._k == 0
        d = self._core.step(transmit)
        self._k += 1
        self._transmissions += int(transmit)
        e = np.asarray(d["errors"][:3], dtype=float) / self.error_scale
        cost = float(np.dot(e, e))
        reward = -(cost + self.lam * float(transmit))
        terminated = truncated = False
        if d["done"]:
            if d["status"] == "diverged":
                terminated = True
                reward -= self.divergence_penalty
            else:
                truncated = True
        self._last = d
        info = self._info(d, transmit, cost)
        if d["done"]:
            info["status"] = d["status"]
            info["error"] = d["error"]
        return self._obs(d), reward, terminated, truncated, info

    def close(self) -> None:
        self._core.close()
        super().close()
