"""The spaces a learner expects: ``action: continuous_normalized`` (a [-1, 1] box mapped
affinely onto the physical one) and ``obs_layout: flat`` (one vector of the dict's parts);
stable-baselines3's env checker passes them without a warning, and a policy trained on them
records them so it is rebuilt on the same spaces."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from gymnasium import spaces

from paddysim.envs.observation import FLAT_ORDER, flat_slices, flatten
from paddysim.envs.paddy_avoid import PaddyAvoidEnv
from perception.errors import InputError

LEARNER = {"action": "continuous_normalized", "obs_layout": "flat"}


def _checker_warnings(env) -> list[str]:
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    return [str(w.message) for w in caught]


@pytest.mark.parametrize("obs", ["ground_truth", "pem"])
@pytest.mark.parametrize("memory", [False, True])
def test_sb3_env_checker_passes_without_warnings(obs, memory):
    pytest.importorskip("stable_baselines3")
    env = PaddyAvoidEnv(scenario="crossing_farmer", obs=obs, memory=memory, **LEARNER)
    assert _checker_warnings(env) == []
    assert env.observation_space.shape == (11 * 4 + 3 + 5 * memory,)
    env.close()


def test_default_spaces_are_unchanged():
    env = PaddyAvoidEnv(scenario="crossing_farmer")
    assert isinstance(env.observation_space, spaces.Dict)
    assert env.action_space == spaces.Box(np.array([0.0, -1.0], np.float32),
                                          np.array([1.2, 1.0], np.float32))
    assert env.config["obs_layout"] == "dict" and env.config["action"] == "continuous"
    env.close()


def test_normalized_action_maps_affinely_onto_the_physical_box():
    env = PaddyAvoidEnv(scenario="crossing_farmer", action="continuous_normalized",
                        v_max=1.0, max_lateral_offset=0.5)
    assert env.action_space == spaces.Box(-1.0, 1.0, (2,), np.float32)
    act = env.action_type.act
    assert act([-1.0, -1.0]) == (0.0, -0.5)  # the physical minimum
    assert act(np.zeros(2, np.float32)) == (0.5, 0.0)  # the middle
    assert act(np.ones(2, np.float32)) == (1.0, 0.5)  # the maximum
    assert act([0.5, -0.25]) == (0.75, -0.125)
    assert act([3.0, -7.0]) == (1.0, -0.5)  # clipped to [-1, 1] first
    env.close()


def test_normalized_action_drives_like_its_physical_command():
    """The same episode, commanded in normalised and in physical units."""
    phys = PaddyAvoidEnv(scenario="crossing_farmer", v_max=1.0, max_lateral_offset=0.5)
    norm = PaddyAvoidEnv(scenario="crossing_farmer", action="continuous_normalized",
                         v_max=1.0, max_lateral_offset=0.5)
    a, b = phys.reset(seed=2)[0], norm.reset(seed=2)[0]
    for k in range(12):
        n = np.array([0.6 - 0.1 * k, 0.2 * (-1) ** k], np.float32)
        a, ra, *_ = phys.step([(float(n[0]) + 1) / 2, float(n[1]) * 0.5])
        b, rb, *_ = norm.step(n)
        assert ra == pytest.approx(rb, abs=1e-9)
    np.testing.assert_allclose(a["machine"], b["machine"], atol=1e-6)
    phys.close()
    norm.close()


def test_flat_slices_are_as_documented():
    env = PaddyAvoidEnv(scenario="crossing_farmer", memory=True, max_obstacles=3)
    assert flat_slices(env.observation_space) == {
        "obstacles": slice(0, 33), "machine": slice(33, 36), "memory": slice(36, 41)}
    env.close()
    env = PaddyAvoidEnv(scenario="crossing_farmer", obs_layout="flat")
    box, parts = env.observation_space, env.observation_type.dict_space()
    assert box.shape == (47,)
    np.testing.assert_array_equal(box.low[:11], parts["obstacles"].low[0])
    np.testing.assert_array_equal(box.high[44:], parts["machine"].high)
    env.close()


@pytest.mark.parametrize("obs", ["ground_truth", "pem"])
def test_flat_observation_is_the_dict_parts_in_order(obs):
    kw = {"scenario": "head_on_approach", "obs": obs, "memory": True}
    as_dict, as_flat = PaddyAvoidEnv(**kw), PaddyAvoidEnv(obs_layout="flat", **kw)
    d, f = as_dict.reset(seed=1)[0], as_flat.reset(seed=1)[0]
    for _ in range(25):
        d, *_ = as_dict.step([0.8, 0.1])
        f, *_ = as_flat.step([0.8, 0.1])
    assert d["obstacles"][0, 0] == 1.0  # the pinned step sees an obstacle
    assert f.dtype == np.float32 and f.shape == (52,)
    assert f in as_flat.observation_space
    np.testing.assert_array_equal(f, np.concatenate([d[k].ravel() for k in FLAT_ORDER]))
    np.testing.assert_array_equal(f[11:22], d["obstacles"][1])  # row by row
    np.testing.assert_array_equal(f[44:47], d["machine"])
    np.testing.assert_array_equal(f[47:52], d["memory"])
    np.testing.assert_array_equal(flatten(d), f)
    as_dict.close()
    as_flat.close()


def test_flat_layout_needs_a_feature_observation():
    with pytest.raises(InputError, match=r"obs_layout: flat needs a feature observation "
                                         r"\(ground_truth, tracks or pem\), not obs='image'"):
        PaddyAvoidEnv(scenario="crossing_farmer", obs="image", obs_layout="flat")


def test_settings_declare_the_new_options():
    from paddysim.envs.config import ENV

    assert ENV.settings["obs_layout"].choices == ("dict", "flat")
    assert ENV.settings["obs_layout"].default == "dict"
    assert "continuous_normalized" in ENV.settings["action"].choices
    assert "continuous_normalized" in ENV.settings["action"].doc


@pytest.mark.parametrize("scaling", ["bounds", "bounds_no_box", "none"])
def test_saved_flat_policy_rebuilds_on_its_spaces(tmp_path, scaling):
    """A policy saved on the learner spaces records them, and SavedPolicy acts as the
    trained network does on the (scaled) flat observation."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from paddysim.rl.saved import SavedPolicy, env_overrides
    from paddysim.rl.train import NET_ARCH, _make_env, add_meta

    config = {"perception": {"pem": None}, **LEARNER}
    train_env = _make_env("head_on_approach", "pem", config, scaling)()
    model = PPO("MlpPolicy", train_env, n_steps=64, seed=0, device="cpu",
                policy_kwargs={"net_arch": NET_ARCH})
    path = tmp_path / "policy.zip"
    model.save(path)
    add_meta(path, {"algo": "ppo", "net_arch": NET_ARCH, "obs": "pem", "config": config,
                    "obs_scaling": scaling})
    assert env_overrides(path) == LEARNER
    env = PaddyAvoidEnv(scenario="head_on_approach", obs="pem", **env_overrides(path))
    policy = SavedPolicy(env, path)
    raw, _ = env.reset(seed=3)
    seen, _ = train_env.reset(seed=3)
    if scaling != "none":
        assert train_env.observation_space == spaces.Box(-1.0, 1.0, (47,), np.float32)
        assert np.abs(seen).max() <= 1.0
    for _ in range(5):
        expected, _ = model.predict(seen, deterministic=True)
        got = policy(raw)
        np.testing.assert_allclose(got, expected, atol=1e-6)
        raw, *_ = env.step(got)
        seen, *_ = train_env.step(got)
    env.close()
    train_env.close()


@pytest.mark.parametrize("setting", [{"obs_layout": "flat"},
                                     {"action": "continuous_normalized"}])
def test_baselines_refuse_the_learner_spaces(setting):
    from paddysim.envs import policies

    env = PaddyAvoidEnv(scenario="crossing_farmer", **setting)
    with pytest.raises(InputError, match="reads the dict observation and answers in m/s"):
        policies.make("stop_if_in_path", env)
    env.close()


@pytest.mark.parametrize("argv, says", [
    (["--init-from", "stop_until_clear", "--set", "obs_layout=flat"],
     "behaviour cloning reads the dict observation"),
    (["--set", "obs_layout=vector"], "obs_layout"),
    (["--set", "action=normalized"], "action"),
])
def test_train_policy_refuses_bad_learner_settings(tmp_path, capsys, argv, says):
    pytest.importorskip("stable_baselines3")
    from paddysim.cli import main

    out = tmp_path / "out"
    assert main(["train-policy", "--scenarios", "head_on_approach", "--steps", "64",
                 "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err, err
    assert not out.exists()
