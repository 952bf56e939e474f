"""The environment's settings: ``default_config()`` and the merge with a user's config.

highway-env style: every setting has a default here; a user passes a partial dict (or
keyword arguments to ``gymnasium.make``) and it is merged in, nested mappings key by key.
An unknown key is a :class:`perception.errors.InputError` that names it and lists the
known ones, so a typo never silently falls back to a default.
"""

from __future__ import annotations

from paddysim.loop.pipeline import merge_config
from perception.errors import InputError

OBS_MODES = ("ground_truth", "tracks", "image", "pem")
ACTION_KINDS = ("continuous", "discrete")


def default_config() -> dict:
    """Every environment setting with its default (units: m, s, m/s)."""
    return {
        "scenario": "crossing_farmer",  # a shipped name or the path of a scenario file
        "obs": "ground_truth",  # ground_truth | tracks | image | pem
        "action": "continuous",  # continuous: Box(speed, lateral offset); discrete: go/slow/stop
        "policy_frequency": None,  # Hz the agent acts at; None = the scenario's camera rate
        "max_obstacles": 4,  # K: obstacle rows in the feature observation
        "memory": False,  # add the blind-zone memory to the observation (paddysim.envs.memory)
        # agent steps between an action and its effect (training robustness to perception
        # latency: a policy must act that much earlier); the first ones hold cruise speed
        "action_delay": 0,
        "v_max": 1.2,  # m/s, top of the speed action
        "max_lateral_offset": 1.0,  # m, |lateral offset| the action may ask for
        "slow_fraction": 0.4,  # discrete "slow" = this share of the scenario's cruise speed
        "goal_distance": 20.0,  # m along the path from the start: reaching it ends the episode
        "time_limit": 90.0,  # s of simulated time before truncation
        "image_size": [160, 120],  # W, H of the "image" observation (rendered at that size)
        "reflections": None,  # None = the scenario's setting; False renders faster
        "collision": {
            "safety_radius": 0.2,  # m between the bodies (PyBullet closest points)
            "min_speed": 0.05,  # m/s: contact with a machine slower than this is no collision
        },
        "reward": {
            "progress": 1.0,  # per metre gained along the path
            "collision": -100.0,  # once, on the collision that ends the episode
            "near_miss": -1.0,  # per second, times (1 - d / near_miss_distance) when closer
            "near_miss_distance": 1.0,  # m between bodies
            "off_path": -0.1,  # per second per metre of cross-track error
            # shaping for training (0 = off): per second while the machine moves, times
            # (1 - ttc / ttc_horizon) when the time to collision is under the horizon
            "ttc": 0.0,
            "ttc_horizon": 3.0,  # s
        },
        "randomize": {
            "enabled": True,  # jitter the scenario's actors per episode seed
            "start_jitter": 0.5,  # m, sigma of each actor's start (ahead and left)
            "speed_jitter": 0.15,  # walking speeds scaled by U(1 - j, 1 + j)
            "max_delay": 10.0,  # s, each actor waits U(0, max_delay) before its script
        },
        "step_aside": {
            "enabled": False,  # farmers step out of the machine's way when it comes near
            "trigger_distance": 4.0,  # m ahead of the machine's front
            "clearance": 1.5,  # m beside the machine's side they step to
            "speed": 1.0,  # m/s
        },
        # perception settings for obs="tracks" (see paddysim.loop.pipeline.default_config); the
        # detector defaults to the noisy oracle when the shipped YOLO weights are missing.
        # Key "pem": the perception error model file for obs="pem" (default: the shipped
        # assets/pem/pem.json)
        "perception": None,
    }


def merge(user: dict | None, **overrides) -> dict:
    """``default_config()`` updated with ``user`` and then ``overrides``; checks values."""
    cfg = merge_config(user, default_config(), "PaddyAvoid config")
    cfg = merge_config(overrides, cfg, "PaddyAvoid config")
    check(cfg)
    return cfg


def _number(cfg: dict, dotted: str, low: float | None = None, high: float | None = None,
            allow_none: bool = False) -> None:
    node = cfg
    for key in dotted.split("."):
        node = node[key]
    if node is None and allow_none:
        return
    if isinstance(node, bool) or not isinstance(node, int | float):
        raise InputError(f"PaddyAvoid config: {dotted} must be a number, got {node!r}")
    if low is not None and node < low or high is not None and node > high:
        raise InputError(f"PaddyAvoid config: {dotted} = {node} is outside {low}..{high}")


def check(cfg: dict) -> None:
    """Raise InputError on a value out of range or of the wrong kind."""
    if cfg["obs"] not in OBS_MODES:
        raise InputError(f"PaddyAvoid config: obs {cfg['obs']!r} is not one of "
                         f"{', '.join(OBS_MODES)}")
    if cfg["action"] not in ACTION_KINDS:
        raise InputError(f"PaddyAvoid config: action {cfg['action']!r} is not one of "
                         f"{', '.join(ACTION_KINDS)}")
    if not isinstance(cfg["scenario"], str):
        raise InputError("PaddyAvoid config: scenario must be a scenario name or file path")
    _number(cfg, "policy_frequency", 0.1, 100.0, allow_none=True)
    if not isinstance(cfg["max_obstacles"], int) or isinstance(cfg["max_obstacles"], bool) \
            or not 1 <= cfg["max_obstacles"] <= 64:
        raise InputError("PaddyAvoid config: max_obstacles must be an integer in 1..64")
    _number(cfg, "v_max", 0.05, 3.0)
    _number(cfg, "max_lateral_offset", 0.0, 3.0)
    _number(cfg, "slow_fraction", 0.0, 1.0)
    _number(cfg, "goal_distance", 0.5, 1000.0)
    _number(cfg, "time_limit", 0.1, 3600.0)
    size = cfg["image_size"]
    if not (isinstance(size, list | tuple) and len(size) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) and 32 <= v <= 4096
                    for v in size)):
        raise InputError(f"PaddyAvoid config: image_size must be [W, H] integers in 32..4096, "
                         f"got {size!r}")
    if not isinstance(cfg["action_delay"], int) or isinstance(cfg["action_delay"], bool) \
            or not 0 <= cfg["action_delay"] <= 50:
        raise InputError("PaddyAvoid config: action_delay must be an integer in 0..50 "
                         "(agent steps)")
    if not isinstance(cfg["memory"], bool):
        raise InputError("PaddyAvoid config: memory must be true or false")
    if cfg["reflections"] is not None and not isinstance(cfg["reflections"], bool):
        raise InputError("PaddyAvoid config: reflections must be true, false or null")
    _number(cfg, "collision.safety_radius", 0.0, 5.0)
    _number(cfg, "collision.min_speed", 0.0, 3.0)
    for key in ("progress", "collision", "near_miss", "off_path", "ttc"):
        _number(cfg, f"reward.{key}")
    _number(cfg, "reward.ttc_horizon", 0.0, 60.0)
    _number(cfg, "reward.near_miss_distance", 0.0, 20.0)
    if not isinstance(cfg["randomize"]["enabled"], bool):
        raise InputError("PaddyAvoid config: randomize.enabled must be true or false")
    _number(cfg, "randomize.start_jitter", 0.0, 10.0)
    _number(cfg, "randomize.speed_jitter", 0.0, 0.9)
    _number(cfg, "randomize.max_delay", 0.0, 600.0)
    if not isinstance(cfg["step_aside"]["enabled"], bool):
        raise InputError("PaddyAvoid config: step_aside.enabled must be true or false")
    _number(cfg, "step_aside.trigger_distance", 0.0, 50.0)
    _number(cfg, "step_aside.clearance", 0.0, 10.0)
    _number(cfg, "step_aside.speed", 0.05, 3.0)
    if cfg["perception"] is not None and not isinstance(cfg["perception"], dict):
        raise InputError("PaddyAvoid config: perception must be a mapping of pipeline "
                         "settings (see paddysim.loop.pipeline.default_config)")
