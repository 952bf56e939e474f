"""The environment's settings, declared once in the schema: :data:`ENV` (with its
``collision``, ``reward``, ``randomize`` and ``step_aside`` groups), :data:`REWARD` and
:data:`PEM` (the ``perception.pem`` file of ``obs="pem"``).

highway-env style: every setting has a default here; a user passes a partial dict (or
keyword arguments to ``gymnasium.make``) and it is merged in, nested mappings key by key,
every value checked (:func:`perception.settings.validate`): an unknown key, a wrong type,
NaN or a value out of range is a :class:`perception.errors.InputError` that names it, so a
typo never silently falls back to a default.
"""

from __future__ import annotations

from paddysim.envs.action import ACTIONS
from paddysim.envs.observation import LAYOUTS, OBSERVATIONS
from perception.settings import Group, Setting, defaults, validate

OBS_MODES = tuple(OBSERVATIONS)  # the registries' keys: one list of the modes
ACTION_KINDS = tuple(ACTIONS)
WHERE = "PaddyAvoid config"


def _f(default: float, doc: str, low: float | None = None, high: float | None = None,
       unit: str = "", nullable: bool = False) -> Setting:
    return Setting("float", default, doc, unit, minimum=low, maximum=high, nullable=nullable)


def _flag(default: bool, doc: str) -> Setting:
    return Setting("bool", default, doc)


REWARD = Group("reward", "the env's reward terms", {
    "progress": _f(1.0, "per metre gained along the path"),
    "collision": _f(-100.0, "once, on the collision that ends the episode"),
    "near_miss": _f(-1.0, "per second, times (1 - d / near_miss_distance) when closer"),
    "near_miss_distance": _f(1.0, "distance between the bodies of a near miss", 0.0, 20.0,
                             "m"),
    "off_path": _f(-0.1, "per second per metre of cross-track error"),
    "ttc": _f(0.0, "shaping (0 = off): per second while moving, times (1 - ttc / "
              "ttc_horizon) under the horizon"),
    "ttc_horizon": _f(3.0, "time-to-collision horizon of the ttc term", 0.0, 60.0, "s"),
})

PEM = Group("pem", "the perception error model of obs='pem' (env key perception.pem)", {
    "pem": Setting("path", None, "pem.json file; null = the shipped assets/pem/pem-v2.json "
                   "(version 2, fitted on the shipped stack; assets/pem/pem.json is the "
                   "version 1 model)", nullable=True),
})

# the perception settings of obs="tracks" (paddysim.loop.pipeline.SCHEMA, checked by
# paddysim.envs.paddy_avoid.env_perception_config) and "pem", the PEM file; the detector
# defaults to the noisy oracle when the shipped YOLO weights are missing
ENV_PERCEPTION = Setting("mapping", None, "perception settings of obs='tracks' "
                         "(`paddysim settings detector|tracker|encoder|oracle`) and pem, the "
                         "PEM file of obs='pem'", nullable=True)

ENV = Group("env", "the PaddyAvoid environment (gymnasium.make kwargs or its config)", {
    "scenario": Setting("str", "crossing_farmer", "a shipped scenario name, a family or the "
                        "path of a scenario file"),
    "obs": Setting("choice", "ground_truth", "observation mode", choices=OBS_MODES),
    "action": Setting("choice", "continuous", "continuous: Box(speed, lateral offset) in "
                      "m/s, m; continuous_normalized: the same on Box(-1, 1), mapped "
                      "affinely (-1 = 0 m/s / -max_lateral_offset, 1 = v_max / "
                      "+max_lateral_offset); discrete: go / slow / stop",
                      choices=ACTION_KINDS),
    "obs_layout": Setting("choice", "dict", "feature modes: dict (obstacles, machine, "
                          "memory) or flat: one Box vector of those parts in that order, "
                          "each row by row (obstacles 11 K, machine 3, memory 5)",
                          choices=LAYOUTS),
    "policy_frequency": _f(None, "agent decisions per second; null = the scenario's camera "
                           "rate", 0.1, 100.0, "Hz", nullable=True),
    "max_obstacles": Setting("int", 4, "K: obstacle rows in the feature observation",
                             minimum=1, maximum=64),
    "memory": _flag(False, "add the blind-zone memory to the observation"),
    "action_delay": Setting("int", 0, "agent steps between an action and its effect",
                            "steps", minimum=0, maximum=50),
    "v_max": _f(1.2, "top of the speed action", 0.05, 3.0, "m/s"),
    "max_lateral_offset": _f(1.0, "|lateral offset| the action may ask for", 0.0, 3.0, "m"),
    "slow_fraction": _f(0.4, "discrete slow = this share of the cruise speed", 0.0, 1.0),
    "goal_distance": _f(20.0, "distance along the path that ends the episode", 0.5, 1000.0,
                        "m"),
    "time_limit": _f(90.0, "simulated time before truncation", 0.1, 3600.0, "s"),
    "image_size": Setting("pair", [160, 120], "W, H of the image observation", "px",
                          minimum=32, maximum=4096),
    "reflections": Setting("bool", None, "null = the scenario's; false renders faster",
                           nullable=True),
    "perception": ENV_PERCEPTION,
}, groups={
    "collision": Group("collision", "when a contact counts", {
        "safety_radius": _f(0.2, "distance between the bodies", 0.0, 5.0, "m"),
        "min_speed": _f(0.05, "contact with a slower machine is no collision", 0.0, 3.0,
                        "m/s"),
    }),
    "reward": REWARD,
    "randomize": Group("randomize", "per-episode jitter of the scenario's actors", {
        "enabled": _flag(True, "jitter the actors per episode seed"),
        "start_jitter": _f(0.5, "sigma of each actor's start (ahead and left)", 0.0, 10.0,
                           "m"),
        "speed_jitter": _f(0.15, "walking speeds scaled by U(1 - j, 1 + j)", 0.0, 0.9),
        "max_delay": _f(10.0, "each actor waits U(0, max_delay) before its script", 0.0,
                        600.0, "s"),
    }),
    "step_aside": Group("step_aside", "farmers stepping out of the machine's way", {
        "enabled": _flag(False, "farmers step aside when the machine comes near"),
        "trigger_distance": _f(4.0, "ahead of the machine's front", 0.0, 50.0, "m"),
        "clearance": _f(1.5, "beside the machine's side they step to", 0.0, 10.0, "m"),
        "speed": _f(1.0, "their speed", 0.05, 3.0, "m/s"),
    }),
})


def default_config() -> dict:
    """Every environment setting with its default (units: m, s, m/s)."""
    out = defaults(ENV)
    # key order as it always was: perception last
    return {**{k: v for k, v in out.items() if k != "perception"}, "perception": None}


def merge(user: dict | None, **overrides) -> dict:
    """``default_config()`` updated with ``user`` and then ``overrides``, every value checked
    against :data:`ENV`."""
    cfg = validate(ENV, user, WHERE, base=default_config(), prefix="")
    return validate(ENV, overrides, WHERE, base=cfg, prefix="")


def check(cfg: dict) -> None:
    """Raise InputError on a value out of range or of the wrong kind (the schema's check)."""
    validate(ENV, cfg, WHERE, prefix="")
