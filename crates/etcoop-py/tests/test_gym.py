"""etcoop.gym.TransmissionEnv: the agent decides each sample whether the command is transmitted
(docs/python.md, "A gymnasium environment").

- it passes gymnasium's env_checker;
- reset(seed=) is deterministic (same seed, same observations and rewards); the run is the
  scenario's loop: always transmitting reproduces a run whose trigger always fires;
- the reward is −(error cost + λ·transmission), the episode the scenario's duration;
- the threshold variant, float32 observations, bad arguments, and the example.
"""
from __future__ import annotations

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import etcoop  # noqa: E402
from etcoop.gym import OBSERVATION, TransmissionEnv  # noqa: E402

SHORT = {"duration": 0.3}


def rollout(env, policy, seed=1):
    obs, info = env.reset(seed=seed)
    seen, rewards, infos = [obs], [], []
    k = 0
    while True:
        obs, r, term, trunc, info = env.step(policy(obs, k))
        seen.append(obs)
        rewards.append(r)
        infos.append(info)
        k += 1
        if term or trunc:
            return np.array(seen), np.array(rewards), infos, term, trunc


def test_it_passes_the_env_checker():
    from gymnasium.utils.env_checker import check_env

    env = TransmissionEnv("paper", set=SHORT)
    check_env(env, skip_render_check=True)
    env.close()
    env = TransmissionEnv("paper", set=SHORT, action="threshold", dtype=np.float32)
    check_env(env, skip_render_check=True)
    env.close()


def test_spaces_and_episode_length():
    env = TransmissionEnv("paper", set=SHORT, lam=2.0)
    assert env.action_space == gymnasium.spaces.Discrete(2)
    assert env.observation_space.shape == (len(OBSERVATION),) == (11,)
    assert env.observation_space.dtype == np.float64
    assert env.decisions == 30
    obs, rew, infos, term, trunc = rollout(env, lambda o, k: k % 3 == 0)
    assert len(rew) == 30 and trunc and not term
    assert infos[-1]["status"] == "finished"
    # Transmissions: every third sample; the reward is −(error cost + λ·transmitted).
    sent = [i["transmitted"] for i in infos]
    assert sent == [k % 3 == 0 for k in range(30)]
    assert infos[-1]["transmissions"] == 10
    cost = np.array([i["error_cost"] for i in infos])
    np.testing.assert_allclose(rew, -(cost + 2.0 * np.array(sent)), rtol=0, atol=1e-12)
    # The error cost is that of the next observation's pose errors in mm / mrad.
    np.testing.assert_allclose(cost, ((obs[1:, :3] / 1e-3) ** 2).sum(axis=1), rtol=1e-12)
    # Time since the last event resets at each transmission.
    assert obs[0, 10] == 0.0
    np.testing.assert_allclose(obs[1:4, 10], [0.01, 0.02, 0.03], atol=1e-12)
    assert np.all(np.isfinite(obs))
    # The controller's trigger signals are observed (the proposed law exposes them).
    assert infos[0]["signals"] and np.all(obs[1:, 6] > 0)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(1)
    env.close()


def test_reset_with_a_seed_is_deterministic():
    noisy = {"duration": 0.3, "network.kind": "bernoulli", "network.loss_prob": 0.3}
    env = TransmissionEnv("paper", set=noisy)
    policy = lambda o, k: int(o[8] > 0.5)  # noqa: E731
    a = rollout(env, policy, seed=7)
    b = rollout(env, policy, seed=7)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    # An episode reset half way through does not disturb the next one.
    env.reset(seed=7)
    env.step(1)
    env.step(0)
    c = rollout(env, policy, seed=7)
    np.testing.assert_array_equal(a[0], c[0])
    env.close()


def test_always_transmitting_is_the_time_triggered_run():
    env = TransmissionEnv("paper", set=SHORT)
    obs, _, _, _, _ = rollout(env, lambda o, k: 1)
    env.close()
    class Always:
        def decide(self, ctx):
            return True

    r = etcoop.run("paper", set=SHORT, trigger=Always(), wall_time=False)
    assert r.summary["communication"]["transmissions"] == 30
    np.testing.assert_allclose(obs[:, 0], r.trace["epx"], rtol=0, atol=1e-15)
    np.testing.assert_allclose(obs[:, 2], r.trace["ephi"], rtol=0, atol=1e-15)


def test_holding_costs_tracking():
    env = TransmissionEnv("paper", set={"duration": 1.0}, lam=0.0)
    _, always, _, _, _ = rollout(env, lambda o, k: 1)
    _, rarely, _, _, _ = rollout(env, lambda o, k: k % 25 == 0)
    env.close()
    assert rarely.sum() < always.sum()


def test_threshold_variant():
    env = TransmissionEnv("paper", set=SHORT, action="threshold", threshold_max=5.0)
    assert env.action_space.shape == (1,)
    obs, rew, infos, _, _ = rollout(env, lambda o, k: np.array([0.3]))
    sent = np.array([i["transmitted"] for i in infos])
    # Transmit when ‖e_m‖ (observation 8 at the decision) reaches the threshold.
    np.testing.assert_array_equal(sent[1:], obs[1:-1, 8] >= 0.3)
    assert sent[0]
    env.close()


def test_float32_observations():
    env = TransmissionEnv("paper", set=SHORT, dtype=np.float32)
    obs, _ = env.reset(seed=1)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    env.close()


def test_bad_arguments():
    with pytest.raises(ValueError, match="lam"):
        TransmissionEnv("paper", lam=-1)
    with pytest.raises(ValueError, match="error_scale"):
        TransmissionEnv("paper", error_scale=(1, 0, 1))
    with pytest.raises(ValueError, match="action"):
        TransmissionEnv("paper", action="both")
    with pytest.raises(ValueError, match="needs a reference"):
        TransmissionEnv("paper-passive")
    with pytest.raises(etcoop.ScenarioError):
        TransmissionEnv("paper", set={"trigger.xi": "x"})
    env = TransmissionEnv("paper", set=SHORT)
    env.reset(seed=1)
    with pytest.raises(ValueError, match="expected 0"):
        env.step(2)
    env.close()


def test_the_example_shows_a_scripted_policy_beating_a_fixed_period(repo):
    import subprocess
    import sys

    p = subprocess.run(
        [sys.executable, str(repo / "examples" / "python" / "gym_policy.py"), "--duration", "2"],
        capture_output=True, text=True, timeout=600,
    )
    assert p.returncode == 0, p.stderr
    lines = dict(
        line.split(":", 1) for line in p.stdout.splitlines() if line.startswith(("band", "fixed"))
    )
    band = float(lines["band"].split()[0])
    fixed = float(lines["fixed"].split()[0])
    assert band > fixed, p.stdout
