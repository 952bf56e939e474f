"""Bound-scaled observations for learned policies (paddysim/rl/scaling.py), and a policy
file that records them."""

from __future__ import annotations

import importlib.util
import io
import json
import zipfile

import numpy as np
import pytest

from paddysim.envs.paddy_avoid import PaddyAvoidEnv
from paddysim.rl.scaling import ScaledObservation, bound_factors, scale
from perception.errors import InputError

needs_sb3 = pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None,
                               reason="needs the rl extra (stable-baselines3)")


def test_factors_put_every_feature_of_the_space_into_minus_one_to_one():
    env = PaddyAvoidEnv(scenario="head_on_approach", obs="pem", action="discrete",
                        memory=True)
    factors = bound_factors(env.observation_space)
    # x ahead is bounded by 100 m, the relative velocity by 20 m/s, a ghost's age by 30 s
    assert factors["obstacles"][0, 3] == pytest.approx(0.01)
    assert factors["obstacles"][0, 5] == pytest.approx(0.05)
    assert factors["memory"][3] == pytest.approx(1 / 30)
    assert factors["machine"].tolist() == pytest.approx([0.2, 0.1, 1.0])
    space = env.observation_space
    space.seed(0)
    for _ in range(50):
        scaled = scale(space.sample(), factors)
        assert all(np.all(np.abs(v) <= 1.0 + 1e-6) for v in scaled.values())
    # the env's own observations, through the wrapper
    wrapped = ScaledObservation(env)
    obs, _ = wrapped.reset(seed=1)
    for _ in range(30):
        assert wrapped.observation_space.contains(obs)
        obs, *_ = wrapped.step(0)
    wrapped.close()


def _policy_file(path, env, meta_extra: dict):
    import torch
    from stable_baselines3.common.policies import MultiInputActorCriticPolicy

    torch.manual_seed(0)
    net = MultiInputActorCriticPolicy(env.observation_space, env.action_space, lambda _: 0.0,
                                      net_arch=[8, 8])
    buf = io.BytesIO()
    torch.save(net.state_dict(), buf)
    meta = {"algo": "ppo", "net_arch": [8, 8], "obs": "pem",
            "config": {"action": "discrete", "memory": True}, **meta_extra}
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("policy.pth", buf.getvalue())
        z.writestr("paddysim.json", json.dumps(meta))
    net.set_training_mode(False)
    return net


@needs_sb3
def test_saved_policy_scales_its_input_as_its_file_says(tmp_path):
    from paddysim.rl.saved import SavedPolicy

    env = PaddyAvoidEnv(scenario="head_on_approach", obs="pem", action="discrete",
                        memory=True)
    net = _policy_file(tmp_path / "p.zip", env, {"obs_scaling": "bounds"})
    policy = SavedPolicy(env, tmp_path / "p.zip")
    factors = bound_factors(env.observation_space)
    obs, _ = env.reset(seed=0)
    for _ in range(20):
        want, _ = net.predict(scale(obs, factors), deterministic=True)
        assert int(policy(obs)) == int(want)
        obs, *_ = env.step(int(want))
    # a file without the key (trained before scaling existed) feeds the raw observation
    net = _policy_file(tmp_path / "old.zip", env, {})
    old = SavedPolicy(env, tmp_path / "old.zip")
    want, _ = net.predict(obs, deterministic=True)
    assert int(old(obs)) == int(want)
    env.close()


@needs_sb3
def test_unknown_scaling_in_a_policy_file_is_an_error_naming_the_field(tmp_path):
    from paddysim.rl.saved import SavedPolicy

    env = PaddyAvoidEnv(scenario="head_on_approach", obs="pem", action="discrete",
                        memory=True)
    _policy_file(tmp_path / "bad.zip", env, {"obs_scaling": "zscore"})
    with pytest.raises(InputError, match="obs_scaling 'zscore'"):
        SavedPolicy(env, tmp_path / "bad.zip")
    env.close()


def test_cloning_data_is_the_baselines_episodes_with_discounted_returns():
    from paddysim.envs import policies
    from paddysim.rl.bc import collect

    def make_env():
        return PaddyAvoidEnv(scenario="head_on_approach", obs="ground_truth",
                             action="discrete", memory=True)

    data = collect(make_env, "stop_if_in_path", 200, seed=3, obs_scaling="bounds")
    n = len(data["actions"])
    assert n >= 200 and data["episodes"] >= 1
    assert all(v.shape[0] == n for v in data["obs"].values())
    assert data["obs"]["obstacles"].shape[1:] == (4, 11)
    assert np.abs(data["obs"]["obstacles"]).max() <= 1.0  # the student's scaled view
    # the first episode replayed: the same actions, and returns that discount its rewards
    env = make_env()
    teacher = policies.make("stop_if_in_path", env)
    obs, _ = env.reset(seed=3)
    teacher.reset()
    rewards, acts = [], []
    while True:
        a = int(np.asarray(teacher(obs)).item())
        acts.append(a)
        obs, r, term, trunc, _ = env.step(a)
        rewards.append(r)
        if term or trunc:
            break
    env.close()
    k = len(rewards)
    assert data["actions"][:k].tolist() == acts
    assert data["returns"][k - 1] == pytest.approx(rewards[-1], rel=1e-5)
    assert data["returns"][k - 2] == pytest.approx(rewards[-2] + 0.99 * rewards[-1], rel=1e-5)
    assert set(acts) >= {0, 2}  # it drove and it stopped for the farmer


@needs_sb3
def test_pretrained_actor_copies_the_baseline():
    from stable_baselines3.common.policies import MultiInputActorCriticPolicy

    from paddysim.rl.bc import collect, pretrain

    def make_env():
        return PaddyAvoidEnv(scenario="head_on_approach", obs="ground_truth",
                             action="discrete", memory=True)

    data = collect(make_env, "stop_if_in_path", 600, seed=0, obs_scaling="bounds")
    env = make_env()
    net = MultiInputActorCriticPolicy(env.observation_space, env.action_space, lambda _: 0.0,
                                      net_arch=[64, 64])
    fit = pretrain(net, data, epochs=30)
    env.close()
    assert fit["accuracy"] >= 0.95 and fit["samples"] == len(data["actions"])


def test_no_box_and_positions_scalings_hide_those_columns_only():
    from paddysim.rl.scaling import factors_for

    env = PaddyAvoidEnv(scenario="head_on_approach", obs="pem", action="discrete",
                        memory=True)
    full = factors_for(env.observation_space, "bounds")["obstacles"]
    no_box = factors_for(env.observation_space, "bounds_no_box")["obstacles"]
    positions = factors_for(env.observation_space, "bounds_positions")["obstacles"]
    assert factors_for(env.observation_space, "none") is None
    assert np.all(no_box[:, 7:] == 0) and np.array_equal(no_box[:, :7], full[:, :7])
    assert np.all(positions[:, 5:] == 0) and np.array_equal(positions[:, :5], full[:, :5])
    env.close()
