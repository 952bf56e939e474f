"""The shipped trained policy (assets/policies/ppo-memory) loads and acts; needs the rl
extra (stable-baselines3), skipped without it."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from paddysim.envs.paddy_avoid import PaddyAvoidEnv

POLICY = Path(__file__).resolve().parents[3] / "assets" / "policies" / "ppo-memory" / \
    "policy.zip"

pytestmark = pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None,
                                reason="needs the rl extra (stable-baselines3)")


def test_shipped_policy_is_small_and_carries_its_env_settings():
    from paddysim.rl.saved import env_overrides, read_meta

    assert POLICY.stat().st_size < 2_000_000
    meta = read_meta(POLICY)
    assert meta["obs"] == "pem" and meta["algo"] == "ppo"
    assert env_overrides(POLICY) == {"action": "discrete", "memory": True}


def test_shipped_policy_acts_in_the_env():
    from paddysim.rl.saved import SavedPolicy, env_overrides

    env = PaddyAvoidEnv(config={"scenario": "head_on_approach", "obs": "pem",
                                **env_overrides(POLICY)})
    policy = SavedPolicy(env, POLICY)
    obs, _ = env.reset(seed=0)
    actions = set()
    for _ in range(50):
        a = policy(obs)
        assert env.action_space.contains(int(a))
        actions.add(int(a))
        obs, _, term, trunc, _ = env.step(a)
        if term or trunc:
            break
    env.close()
    assert actions  # it answered every step with a valid action


CLONE = POLICY.parents[1] / "ppo-bc" / "policy.zip"


def test_shipped_clone_policy_stops_for_the_head_on_farmer_under_pem():
    from paddysim.envs.evaluate import run_episode
    from paddysim.rl.saved import SavedPolicy, env_overrides, read_meta

    meta = read_meta(CLONE)
    assert meta["obs_scaling"] == "bounds" and meta["init"]["from"] == "stop_until_clear"
    env = PaddyAvoidEnv(config={"scenario": "head_on_approach", "obs": "pem",
                                **env_overrides(CLONE)})
    out = run_episode(env, SavedPolicy(env, CLONE), seed=0)
    env.close()
    assert not out["collision"] and out["reached_goal"]
    assert 40.0 < out["time_s"] < 50.0  # the baseline's pace (44.1 s under pem)
