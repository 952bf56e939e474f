"""A randomised scenario family for training: ``encounters:train`` and ``encounters:heldout``.

Each episode draws a fresh scenario from templates, from the episode's seeded generator:
one or two actors, each from a template (coordinates ``[ahead, left]`` m from the machine's
start; the machine drives ahead at 0.7 m/s):

- ``head_on``: a farmer walks towards the machine along its lane and past it;
- ``crossing``: a farmer crosses the lane, after an optional pause;
- ``worker``: a farmer squats or bends in the lane for a while, then walks out of it;
- ``buffalo_crossing``: a water buffalo crosses the lane;
- ``grazing``: a buffalo grazes beside the lane.

Start points, goals, speeds, pauses and postures are drawn from ranges; every actor yields
(``yield: true``: it does not walk into the machine). The family's seeds are split: a seed
``v`` belongs to the held-out set when ``v % HELDOUT_EVERY == 0`` and to the training set
otherwise, so an env on ``encounters:train`` never draws a held-out scenario and one on
``encounters:heldout`` draws only those.
"""

from __future__ import annotations

import numpy as np

from paddysim.scenario import Scenario
from paddysim.scenario.schema import validate
from perception.errors import InputError

FAMILIES = ("encounters",)
SPLITS = ("train", "heldout")
HELDOUT_EVERY = 5
_BASE = {"description": "randomised encounters (paddysim.envs.family)", "duration": 60.0,
         "transplanter": {"speed": 0.7, "start_pass": 8, "start_along": 6.0}}


def parse(name: str) -> tuple[str, str] | None:
    """``"encounters:train"`` → ("encounters", "train"); None for anything else; a known
    family with a bad split is an InputError."""
    family, sep, split = name.partition(":")
    if family not in FAMILIES or not sep:
        return None
    if split not in SPLITS:
        raise InputError(f"scenario {name!r}: the split must be one of {', '.join(SPLITS)}")
    return family, split


def split_seed(seed: int, split: str) -> int:
    """The seed of ``split`` that ``seed`` maps to (itself when it already belongs)."""
    if split == "heldout":
        return seed - seed % HELDOUT_EVERY
    return seed + 1 if seed % HELDOUT_EVERY == 0 else seed


def base_scenario(name: str) -> Scenario:
    """The family's settings without actors (camera, time step, machine)."""
    return Scenario(name, name, validate(dict(_BASE, actors=[]), name, {}))


def _side(rng: np.random.Generator) -> float:
    return 1.0 if rng.random() < 0.5 else -1.0


def _crosser(rng: np.random.Generator, kind: str, ahead: tuple[float, float],
             side: tuple[float, float], max_pause: float, speed: tuple[float, float]) -> dict:
    """An actor that starts ``side`` m to one side, ``ahead`` m in front, waits up to
    ``max_pause`` s, then crosses the lane to the other side (the draws in this order)."""
    u = rng.uniform
    x, s = u(*ahead), _side(rng)
    return {"kind": kind, "start": [x, s * u(*side)], "heading": -90.0 * s,
            "script": [{"pause": u(0.0, max_pause)},
                       {"walk_to": [x + rng.normal(0.0, 1.0), -s * u(*side)],
                        "speed": u(*speed)}]}


def _actor(kind: str, rng: np.random.Generator) -> dict:
    u = rng.uniform
    if kind == "head_on":
        x, y = u(10.0, 18.0), rng.normal(0.0, 0.3)
        return {"kind": "farmer", "start": [x, y], "heading": 180.0,
                "script": [{"pause": u(0.0, 6.0)},
                           {"walk_to": [u(-6.0, -3.0), y + rng.normal(0.0, 0.2)],
                            "speed": u(0.5, 1.0)}]}
    if kind == "crossing":
        return _crosser(rng, "farmer", (5.0, 16.0), (4.0, 7.0), 8.0, (0.6, 1.1))
    if kind == "worker":
        x, s = u(6.0, 16.0), _side(rng)
        posture = "squat" if rng.random() < 0.5 else "bend"
        return {"kind": "farmer", "start": [x, rng.normal(0.0, 0.4)], "heading": 90.0 * s,
                "posture": posture,
                "script": [{"posture": posture, "for": u(3.0, 12.0)},
                           {"walk_to": [x + rng.normal(0.0, 0.5), s * u(3.0, 5.0)],
                            "speed": u(0.5, 0.9)}]}
    if kind == "buffalo_crossing":
        return _crosser(rng, "buffalo", (8.0, 18.0), (5.0, 8.0), 6.0, (0.4, 0.8))
    # grazing
    return {"kind": "buffalo", "start": [u(6.0, 18.0), _side(rng) * u(2.8, 5.0)],
            "heading": u(0.0, 360.0), "posture": "graze",
            "script": [{"posture": "graze", "for": 600.0}]}


TEMPLATES = ("head_on", "crossing", "worker", "buffalo_crossing", "grazing")
WEIGHTS = (0.3, 0.25, 0.2, 0.15, 0.1)


def draw(name: str, seed: int) -> Scenario:
    """The scenario of ``seed`` (already in the right split) in family ``name``."""
    rng = np.random.default_rng(seed)
    n = 1 if rng.random() < 0.6 else 2
    actors = []
    for i in range(n):
        kind = TEMPLATES[int(rng.choice(len(TEMPLATES), p=WEIGHTS))]
        a = _actor(kind, rng)
        a["yield"] = True
        a["id"] = i + 1
        actors.append(a)
    data = validate(dict(_BASE, seed=int(seed) % (2**31 - 1), actors=actors), name, {})
    return Scenario(name, name, data)
