"""Observation and action modes come from the registries of ``paddysim.envs.observation``
and ``paddysim.envs.action``; short recorded episodes show the env computes the same
observations, rewards and infos, byte for byte, as before the modes moved there."""

from __future__ import annotations

import hashlib
import math
import struct
from typing import Any

import numpy as np
import pytest

from paddysim.envs.action import ACTIONS, action_factory
from paddysim.envs.observation import OBSERVATIONS, observation_factory
from paddysim.envs.paddy_avoid import PaddyAvoidEnv
from perception.errors import InputError


def _encode(value: Any, out: list[bytes]) -> None:
    """Append a canonical byte encoding of ``value`` (arrays by dtype, shape and bytes;
    objects by class name and fields, in order). Floats are rounded to 6 significant
    digits first, so that a last-bit difference of another CPU's maths library does not
    read as a change of the env, while any change of behaviour still does."""
    if isinstance(value, np.ndarray):
        out.append(f"nd{value.dtype.str}{value.shape}".encode())
        if value.dtype.kind == "f":
            value = np.array([float(f"{x:.6g}") for x in value.ravel()], np.float64)
        out.append(np.ascontiguousarray(value).tobytes())
    elif isinstance(value, bool | np.bool_):
        out.append(b"T" if value else b"F")
    elif isinstance(value, int | np.integer):
        out.append(f"i{int(value)};".encode())
    elif isinstance(value, float | np.floating):
        out.append(b"f" + struct.pack("<d", float(f"{float(value):.6g}")))
    elif value is None or isinstance(value, str):
        out.append(f"s{value!r};".encode())
    elif isinstance(value, dict):
        out.append(f"d{len(value)}".encode())
        for key, item in value.items():
            _encode(key, out)
            _encode(item, out)
    elif isinstance(value, list | tuple):
        out.append(f"{type(value).__name__}{len(value)}".encode())
        for item in value:
            _encode(item, out)
    elif hasattr(value, "_asdict"):
        out.append(type(value).__name__.encode())
        _encode(value._asdict(), out)
    elif hasattr(value, "__dataclass_fields__"):
        out.append(type(value).__name__.encode())
        _encode({k: getattr(value, k) for k in value.__dataclass_fields__}, out)
    else:
        raise TypeError(f"cannot encode {type(value).__name__}")


def _continuous(n: int) -> list[np.ndarray]:
    """A fixed speed / offset sequence (m/s, m), some of it beyond the bounds (clipped)."""
    return [np.array([0.2 + 0.12 * (i % 12), 1.4 * math.sin(i / 4)], np.float32)
            for i in range(n)]


def _discrete(n: int) -> list[int]:
    return [(0, 0, 1, 2, 1, 0)[i % 6] for i in range(n)]


def _digest(kwargs: dict, actions: list, seed: int) -> tuple[str, int]:
    """sha256 of a recorded episode (reset, then one step per action until it ends) and
    the number of steps taken."""
    env = PaddyAvoidEnv(**kwargs)
    out: list[bytes] = []
    _encode(repr(env.observation_space), out)
    _encode(repr(env.action_space), out)
    obs, info = env.reset(seed=seed)
    _encode((obs, info), out)
    steps = 0
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        _encode((obs, reward, terminated, truncated, info), out)
        steps += 1
        if terminated or truncated:
            break
    env.close()
    return hashlib.sha256(b"".join(out)).hexdigest(), steps


# each expected digest was recorded on the env before its modes came from the registries
# (floats to 6 significant digits), and again when info gained the contact keys and
# distances became body gaps (lower bounds far off): observations the same, rewards the
# same but three steps of the ghost case (the ellipsoid hulls, a centimetre nearer); the
# pem cases name the version 1 model they were recorded with
V1 = {"perception": {"pem": "assets/pem/pem.json"}}
CASES = {
    "ground_truth-continuous": (
        {"scenario": "crossing_farmer"}, _continuous(30), 3,
        "67bef7570ce7ad3656eadfeff1ebe708da07889af0fbc36a58db934a986d81f6", 30),
    "ground_truth-discrete-memory-delay": (
        {"scenario": "head_on_approach", "action": "discrete", "memory": True,
         "action_delay": 2}, _discrete(30), 1,
        "8428f13c04968c94da050b842dc0d6b33d6efbd69ef4ba7c8f000e980d9b2941", 30),
    "pem-continuous-memory": (
        {"scenario": "head_on_approach", "obs": "pem", "memory": True, **V1}, _continuous(30), 2,
        "ad134f48edf5fdca009bea161688b9993d9c47a42c6de5b4121573aecd6eef17", 30),
    "pem-discrete": (
        {"scenario": "crossing_farmer", "obs": "pem", "action": "discrete", **V1}, _discrete(30),
        4,
        "143857ae89cec34da94bf83a693ddaca4795e9460c76393dd3e96d66bb521655", 30),
    "pem-discrete-memory-ghost": (  # the blind-zone memory holds a ghost from step 118
        {"scenario": "head_on_approach", "obs": "pem", "action": "discrete", "memory": True,
         **V1}, _discrete(130), 1,
        "01809ff127278dfbfcaff5ac22ccc814ed4cfce1db97c7c1670723b515ed6122", 130),
}


def test_image_episode_is_the_same_bytes_for_the_same_seed():
    # rendered pixels depend on the host's software OpenGL, so no pinned digest here
    kwargs = {"scenario": "crossing_farmer", "obs": "image", "image_size": [64, 48],
              "reflections": False}
    first, steps = _digest(kwargs, _continuous(3), 0)
    assert steps == 3 and _digest(kwargs, _continuous(3), 0) == (first, 3)


@pytest.mark.parametrize("name", list(CASES))
def test_recorded_episode_is_unchanged(name):
    kwargs, actions, seed, expected, steps = CASES[name]
    digest, taken = _digest(kwargs, actions, seed)
    assert taken == steps
    assert digest == expected, f"{name}: the episode's bytes changed"


def test_schema_choices_are_the_registries():
    from paddysim.envs.config import ENV

    assert ENV.settings["obs"].choices == tuple(OBSERVATIONS) == \
        ("ground_truth", "tracks", "image", "pem")
    assert ENV.settings["action"].choices == tuple(ACTIONS) == \
        ("continuous", "discrete", "continuous_normalized")


@pytest.mark.parametrize("obs", list(OBSERVATIONS))
@pytest.mark.parametrize("action", list(ACTIONS))
def test_env_holds_the_registered_types(obs, action):
    env = PaddyAvoidEnv(scenario="crossing_farmer", obs=obs, action=action,
                        image_size=[64, 48])
    assert type(env.observation_type) is OBSERVATIONS[obs]
    assert type(env.action_type) is ACTIONS[action]
    assert env.observation_space == env.observation_type.space()
    assert env.action_space == env.action_type.space()
    assert env.perception is None  # built per episode, and only for tracks
    env.close()


def test_factories_name_the_key_and_the_known_types():
    env = PaddyAvoidEnv(scenario="crossing_farmer")
    for value in ("pixels", 3, ["image"]):
        with pytest.raises(InputError, match="obs .* is not one of ground_truth, tracks, "
                                             "image, pem"):
            observation_factory(env, {**env.config, "obs": value})
        with pytest.raises(InputError, match="action .* is not one of continuous, discrete"):
            action_factory(env, {**env.config, "action": value})
    env.close()


def test_actions_decode_as_documented():
    env = PaddyAvoidEnv(scenario="crossing_farmer", action="discrete", slow_fraction=0.5)
    go, slow, stop = (env.action_type.act(a) for a in (0, np.int64(1), np.array(2)))
    assert go == (env.cruise_speed, 0.0) and slow == (0.5 * env.cruise_speed, 0.0)
    assert stop == (0.0, 0.0)
    with pytest.raises(ValueError, match="not in 0..2"):
        env.action_type.act(3)
    env.close()
    env = PaddyAvoidEnv(scenario="crossing_farmer", v_max=1.0, max_lateral_offset=0.5)
    assert env.action_type.act([2.0, -3.0]) == (1.0, -0.5)  # clipped to the box
    assert env.action_type.act(np.array([0.25, 0.125], np.float32)) == (0.25, 0.125)
    env.close()


def test_memory_needs_a_feature_observation():
    with pytest.raises(InputError, match=r"memory needs a feature observation "
                                         r"\(ground_truth, tracks or pem\), not obs='image'"):
        PaddyAvoidEnv(scenario="crossing_farmer", obs="image", memory=True)
    env = PaddyAvoidEnv(scenario="crossing_farmer", obs="pem", memory=True)
    assert set(env.observation_space.spaces) == {"obstacles", "machine", "memory"}
    env.close()


@pytest.mark.parametrize("key, value", [
    ("obs", "pixels"), ("obs", ""), ("obs", "GROUND_TRUTH"), ("obs", "ground truth"),
    ("obs", 1), ("obs", None), ("obs", True), ("obs", ["image"]), ("obs", {"type": "image"}),
    ("action", "joystick"), ("action", "Discrete"), ("action", 0), ("action", None),
    ("action", False), ("action", ["discrete"]), ("action", {"type": "discrete"}),
])
def test_bad_mode_is_an_input_error_naming_the_key(key, value):
    with pytest.raises(InputError) as err:
        PaddyAvoidEnv(scenario="crossing_farmer", config={key: value})
    message = str(err.value)
    assert key in message and "\n" not in message.strip()
    known = OBSERVATIONS if key == "obs" else ACTIONS
    assert all(name in message for name in known), message


def test_tracks_episode_builds_its_pipeline():
    env = PaddyAvoidEnv(scenario="head_on_approach", obs="tracks", reflections=False,
                        image_size=[64, 48], perception={"detector": {"kind": "oracle"}})
    env.reset(seed=0)
    assert env.perception is env.observation_type.pipeline is not None
    assert env.perception.kind == "oracle"
    env.close()
