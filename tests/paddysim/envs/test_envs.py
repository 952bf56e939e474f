"""PaddyAvoid-v0: registration, env checker per observation mode, collisions, baselines,
determinism, config errors, vector envs and the eval-policy command."""

from __future__ import annotations

import json
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import paddysim  # noqa: F401  registers the env
from paddysim.cli import main as cli_main
from paddysim.envs import ENV_ID, policies
from paddysim.envs.evaluate import run_episode
from paddysim.envs.paddy_avoid import PaddyAvoidEnv
from perception.errors import InputError


def _episode(env, name: str, seed: int) -> dict:
    return run_episode(env, policies.make(name, env), seed)


def test_import_registers_without_heavy_modules():
    code = ("import sys, gymnasium, paddysim; gymnasium.spec('paddysim/PaddyAvoid-v0'); "
            "print('pybullet' in sys.modules, 'torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "False"]


def test_check_env_ground_truth():
    env = gym.make(ENV_ID, scenario="crossing_farmer").unwrapped
    check_env(env, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("action", ["continuous", "discrete"])
def test_spaces_and_info(action):
    env = gym.make(ENV_ID, scenario="head_on_approach", action=action)
    obs, info = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    assert obs["obstacles"][0, 0] == 1.0 and obs["obstacles"][0, 1] == 1.0  # a person
    assert 10 < obs["obstacles"][0, 3] < 20  # about 16 m ahead
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    for key in ("min_distance", "time_to_collision", "collision", "tracks", "ground_truth"):
        assert key in info
    assert info["ground_truth"][0]["class_name"] == "person"
    assert np.isfinite(info["time_to_collision"])  # the farmer walks towards the machine
    env.close()


def test_check_env_image_small():
    env = PaddyAvoidEnv(scenario="crossing_farmer", obs="image", image_size=[64, 48],
                        render_mode="rgb_array", reflections=False)
    check_env(env)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (48, 64, 3) and obs.dtype == np.uint8 and obs.std() > 0
    env.close()


@pytest.mark.slow
def test_check_env_tracks():
    env = PaddyAvoidEnv(scenario="crossing_farmer", obs="tracks", render_mode="rgb_array",
                        reflections=False)
    check_env(env)
    env.close()


def test_tracks_see_the_farmer():
    env = PaddyAvoidEnv(scenario="head_on_approach", obs="tracks", reflections=False,
                        randomize={"enabled": False})
    obs, _ = env.reset(seed=0)
    for _ in range(6):  # deep SORT confirms after n_init frames
        obs, *_, info = env.step(np.array([0.0, 0.0], np.float32))
    assert info["tracks"], "no confirmed track of the farmer"
    row = obs["obstacles"][0]
    assert row[0] == 1.0 and 12 < row[3] < 20 and abs(row[4]) < 1.5
    env.close()


def test_collision_terminates_with_penalty():
    env = PaddyAvoidEnv(scenario="head_on_approach")
    out = _episode(env, "always_go", 0)
    assert out["collision"] and not out["truncated"]
    obs, info = env.reset(seed=0)
    while True:
        obs, reward, terminated, truncated, info = env.step(np.array([0.7, 0.0], np.float32))
        if terminated or truncated:
            break
    assert terminated and info["collision"]
    assert info["reward_parts"]["collision"] == env.config["reward"]["collision"]
    assert reward <= env.config["reward"]["collision"] + 1.0
    env.close()


def test_stop_if_in_path_never_collides_head_on_while_always_go_does():
    env = PaddyAvoidEnv(scenario="head_on_approach")
    seeds = range(4)
    go = [_episode(env, "always_go", s)["collision"] for s in seeds]
    stop = [_episode(env, "stop_if_in_path", s) for s in seeds]
    assert any(go)
    assert not any(e["collision"] for e in stop)
    assert all(e["reached_goal"] for e in stop)
    env.close()


def test_farmers_step_aside_when_asked():
    env = PaddyAvoidEnv(scenario="head_on_approach", step_aside={"enabled": True})
    outs = [_episode(env, "always_go", s) for s in range(3)]
    assert not any(e["collision"] for e in outs)
    assert all(e["reached_goal"] for e in outs)
    env.close()


def test_seeded_resets_are_reproducible():
    def roll(seed):
        env = PaddyAvoidEnv(scenario="crossing_farmer")
        obs, _ = env.reset(seed=seed)
        trace = [obs["obstacles"].copy()]
        for i in range(40):
            obs, r, *_ = env.step(np.array([0.6, 0.3 * np.sin(i / 5)], np.float32))
            trace.append(np.r_[obs["obstacles"].ravel(), obs["machine"], r])
        env.close()
        return trace

    a, b, c = roll(5), roll(5), roll(6)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c, strict=True))


@pytest.mark.parametrize("kwargs, words", [
    ({"rewrd": {}}, ["unknown setting 'rewrd'", "reward"]),
    ({"reward": {"colision": -5}}, ["reward", "'colision'"]),
    ({"obs": "pixels"}, ["obs", "pixels"]),
    ({"v_max": -1}, ["v_max"]),
    ({"perception": {"detector": {"knd": "x"}}}, ["perception.detector", "'knd'"]),
])
def test_bad_config_gives_clear_errors(kwargs, words):
    with pytest.raises(InputError) as err:
        gym.make(ENV_ID, scenario="crossing_farmer", **kwargs)
    for word in words:
        assert word in str(err.value)


def test_vector_envs():
    fns = [lambda: PaddyAvoidEnv(scenario="crossing_farmer")] * 2
    for cls in (gym.vector.SyncVectorEnv, gym.vector.AsyncVectorEnv):
        venv = cls(fns)
        obs, info = venv.reset(seed=[0, 1])
        assert obs["obstacles"].shape == (2, 4, 11)
        for _ in range(3):
            obs, r, term, trunc, info = venv.step(np.tile([0.7, 0.0], (2, 1)).astype(np.float32))
        assert r.shape == (2,) and info["min_distance"].shape == (2,)
        venv.close()


def test_eval_policy_command(tmp_path, capsys):
    out = tmp_path / "eval.json"
    rc = cli_main(["eval-policy", "always_go", "--scenario", "head_on_approach", "--episodes",
                   "2", "--no-gap", "--quiet", "--json", str(out)])
    assert rc == 0
    report = json.loads(out.read_text())
    gt = report["results"]["ground_truth"]
    assert gt["episodes"] == 2 and gt["collision_rate"] == 1.0
    assert report["perception_gap"] is None
    assert "collisions" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [
    ["eval-policy", "drive_blind", "--scenario", "head_on_approach"],
    ["eval-policy", "always_go", "--scenario", "no_such_scenario"],
    ["eval-policy", "stop_if_in_path", "--scenario", "head_on_approach", "--obs", "image"],
    ["eval-policy", "always_go", "--scenario", "head_on_approach", "--set", "rewrd.x=1"],
])
def test_eval_policy_bad_input_exits_2(argv, capsys):
    assert cli_main(argv) == 2
    assert "error" in capsys.readouterr().err


def test_ttc_shaping_is_off_by_default_and_hand_computable():
    from paddysim.envs.config import merge
    from paddysim.envs.reward import StepOutcome, reward

    cfg = merge(None)
    step = StepOutcome(progress=0.07, min_distance=2.0, cross_track=0.0, collision=False,
                       dt=0.1, time_to_collision=1.5, moving=True)
    r, parts = reward(step, cfg)
    assert parts["ttc"] == 0.0 and r == pytest.approx(0.07)
    cfg = merge({"reward": {"ttc": -2.0, "ttc_horizon": 3.0}})
    r, parts = reward(step, cfg)
    assert parts["ttc"] == pytest.approx(-2.0 * (1 - 1.5 / 3.0) * 0.1)  # -0.1
    assert r == pytest.approx(0.07 - 0.1)
    standing = StepOutcome(0.0, 2.0, 0.0, False, 0.1, 0.5, moving=False)
    assert reward(standing, cfg)[1]["ttc"] == 0.0  # a machine standing still is not warned
    far = StepOutcome(0.07, 2.0, 0.0, False, 0.1, 4.0, moving=True)
    assert reward(far, cfg)[1]["ttc"] == 0.0  # beyond the horizon


def test_ttc_shaping_warns_before_the_collision():
    env = PaddyAvoidEnv(scenario="head_on_approach", obs="ground_truth",
                        reward={"ttc": -2.0})
    env.reset(seed=0)
    warned, collided = 0.0, False
    for _ in range(900):
        _, _, term, trunc, info = env.step(np.array([env.cruise_speed, 0.0], np.float32))
        warned += info["reward_parts"]["ttc"]
        if term or trunc:
            collided = info["collision"]
            break
    env.close()
    assert collided and warned < -0.5  # the penalty came before the collision's -100


def test_action_delay_applies_each_command_that_many_steps_later():
    def speeds(delay: int) -> list[float]:
        env = PaddyAvoidEnv(scenario="crossing_farmer", action="discrete",
                            action_delay=delay)
        env.reset(seed=0)
        out = []
        for a in [2] * 12:  # stop, from the first step
            out.append(env.step(a)[4]["speed"])
        env.close()
        return out

    now, late = speeds(0), speeds(3)
    assert min(late[:3]) > 0.6  # the three commands in flight keep cruise speed
    assert now[2] < late[2]
    # from then on the delayed run slows like the immediate one, three steps behind
    assert late[3:12] == pytest.approx(now[0:9], abs=0.02)
    with pytest.raises(InputError, match="action_delay"):
        PaddyAvoidEnv(action_delay=-1)
