"""Gymnasium's own check_env on simip_gym.PackEnv. Gymnasium is not packaged in Debian 12: the
test is skipped, and says so, where it cannot be imported."""
import os

import pytest

gymnasium = pytest.importorskip(
    "gymnasium", reason="gymnasium is not importable here (not packaged in Debian 12)")

import simip_gym  # noqa: E402  (after the skip: it imports gymnasium)
from gymnasium.utils.env_checker import check_env  # noqa: E402

SRC = os.environ.get("SIMIP_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))


def test_check_env_passes():
    env = simip_gym.PackEnv(os.path.join(SRC, "scenes", "one_object.json"), scale=0.25)
    check_env(env, skip_render_check=False)
    env.close()


def test_registered_and_a_random_agent_runs():
    env = gymnasium.make("simip/Pack-v0", scene=os.path.join(SRC, "scenes", "one_object.json"),
                         scale=0.25, max_steps=3)
    obs, info = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        done = terminated or truncated
    env.close()
