"""The reward of one agent step, and what counts as a collision or a near miss.

``progress`` pays per metre gained along the path, so the whole episode can earn at most
``goal_distance`` x ``progress``; the penalties are per second (near miss, off path, and the
optional ``ttc`` shaping: off by default) or once (collision). There is no per-step living
cost and no bonus for ending: stopping earns nothing, and a collision costs more than any
run of per-second penalties within the time limit, so ending an episode early never pays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class StepOutcome:
    progress: float  # m gained along the path this step
    min_distance: float  # m between the machine's bodies and the nearest actor's
    cross_track: float  # m
    collision: bool
    dt: float  # s of this agent step
    time_to_collision: float = float("inf")  # s (the env's info), inf when nothing closes in
    moving: bool = False  # the machine drives at collision.min_speed or more


def is_collision(distances: np.ndarray, ahead: np.ndarray, machine_speed: float,
                 cfg: dict) -> bool:
    """A collision: some actor's body closer than the safety radius to the machine's while
    the machine drives towards it — moving at ``min_speed`` or more with the actor ahead of
    its middle (``ahead`` > 0, m). A farmer who walks into a machine standing still, or who
    is left behind by one driving away, is not the machine's collision."""
    c = cfg["collision"]
    if machine_speed < c["min_speed"]:
        return False
    radius = c["safety_radius"]
    return any(d < radius and a > 0 for d, a in zip(np.asarray(distances).tolist(),
                                                     np.asarray(ahead).tolist(), strict=True))


def near_miss_weight(min_distance: float, cfg: dict) -> float:
    """0 beyond ``near_miss_distance``, rising linearly to 1 at contact."""
    d0 = cfg["reward"]["near_miss_distance"]
    if d0 <= 0 or not np.isfinite(min_distance):
        return 0.0
    return float(max(0.0, 1.0 - min_distance / d0))


def ttc_weight(time_to_collision: float, moving: bool, cfg: dict) -> float:
    """0 when the machine stands or nothing closes within ``ttc_horizon`` s, rising
    linearly to 1 at contact: a dense warning of the collision penalty to come."""
    horizon = cfg["reward"]["ttc_horizon"]
    if not moving or horizon <= 0 or not time_to_collision < horizon:
        return 0.0
    return float(1.0 - max(time_to_collision, 0.0) / horizon)


def reward(out: StepOutcome, cfg: dict) -> tuple[float, dict]:
    """The step's reward and its parts (for ``info['reward_parts']``)."""
    r = cfg["reward"]
    parts = {
        "progress": r["progress"] * out.progress,
        "near_miss": r["near_miss"] * near_miss_weight(out.min_distance, cfg) * out.dt,
        "off_path": r["off_path"] * abs(out.cross_track) * out.dt,
        "collision": r["collision"] if out.collision else 0.0,
        "ttc": r["ttc"] * ttc_weight(out.time_to_collision, out.moving, cfg) * out.dt
        if r["ttc"] else 0.0,
    }
    return float(sum(parts.values())), parts
