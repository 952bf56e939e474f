"""Per-episode scenario randomisation, drawn from the episode's seeded generator.

So that collision rates over seeds mean something, each episode jitters the scenario's
actors (when ``randomize.enabled``): each start point moves by N(0, start_jitter) m ahead
and left, every walking speed in its script is scaled by U(1 - speed_jitter,
1 + speed_jitter), and each actor with a script waits U(0, max_delay) s (holding its
posture) before the script begins. Everything else is the scenario as written.
"""

from __future__ import annotations

import copy

import numpy as np

from paddysim.scenario import Scenario

DEFAULT_SPEED = {"farmer": 0.9, "buffalo": 0.7}  # as paddysim.world.world.World._motion


def _pause(seconds: float, posture: str | None) -> dict:
    """The wait before an actor's script: a pause marked ``delay``, so that the script's
    ``after:`` triggers do not count it as a step."""
    return {"walk_to": None, "speed": None, "pause": float(seconds), "posture": posture,
            "for": None, "turn_to": None, "wander": None, "follow": None, "delay": True}


def jitter(scenario: Scenario, rng: np.random.Generator, cfg: dict) -> Scenario:
    """A copy of ``scenario`` with its actors jittered as the module docstring says."""
    data = copy.deepcopy(scenario.data)
    for actor in data["actors"]:
        # draw the same numbers whatever the script holds, so streams stay aligned
        d_start = rng.normal(0.0, 1.0, 2) * cfg["start_jitter"]
        scale = 1.0 + rng.uniform(-1.0, 1.0) * cfg["speed_jitter"]
        delay = rng.uniform(0.0, 1.0) * cfg["max_delay"]
        actor["start"] = [actor["start"][0] + float(d_start[0]),
                          actor["start"][1] + float(d_start[1])]
        for step in actor["script"]:
            if step["walk_to"] is not None:
                step["speed"] = float(np.clip((step["speed"] or DEFAULT_SPEED[actor["kind"]])
                                              * scale, 0.05, 3.0))
            for key in ("wander", "follow"):
                if step[key] is not None:
                    step[key]["speed"] = float(np.clip(step[key]["speed"] * scale, 0.05, 3.0))
        if actor["script"] and delay > 0:
            actor["script"].insert(0, _pause(delay, actor["posture"]))
    return Scenario(scenario.name, scenario.source, data)
