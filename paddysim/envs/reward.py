"""The reward of one agent step, and what counts as a collision, a contact with a stopped
machine or a near miss. Every distance is the gap between the bodies (m, PyBullet closest
points between the machine's parts and the actor's: 0 on contact), see
:meth:`paddysim.world.world.World.min_distances`.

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


def in_contact(distances: np.ndarray, cfg: dict) -> np.ndarray:
    """Which actors (bool, shape of ``distances``) touch the machine: their bodies' gap
    (m, PyBullet closest points) at most ``collision.safety_radius``."""
    return np.asarray(distances, float) <= cfg["collision"]["safety_radius"]


def is_moving(machine_speed: float, cfg: dict) -> bool:
    """The machine drives: its speed (m/s) is ``collision.min_speed`` or more."""
    return machine_speed >= cfg["collision"]["min_speed"]


def is_collision(distances: np.ndarray, ahead: np.ndarray, machine_speed: float,
                 cfg: dict) -> bool:
    """A collision: some actor touches the machine (:func:`in_contact`) while the machine
    drives towards it — moving (:func:`is_moving`) with the actor ahead of its middle
    (``ahead`` > 0, m). A farmer who walks into a machine standing still
    (:func:`is_contact_while_stopped`), or who is left behind by one driving away, is not
    the machine's collision."""
    if not is_moving(machine_speed, cfg):
        return False
    return bool(np.any(in_contact(distances, cfg) & (np.asarray(ahead, float) > 0)))


def is_contact_while_stopped(distances: np.ndarray, machine_speed: float, cfg: dict) -> bool:
    """Contact with a stopped machine: some actor touches it (:func:`in_contact`) while its
    speed is under ``collision.min_speed``. Reported apart from a collision: the machine
    did stop, but a person still reached it (walked into it, or it stopped too close)."""
    return not is_moving(machine_speed, cfg) and bool(np.any(in_contact(distances, cfg)))


def is_contact_while_driving_away(distances: np.ndarray, ahead: np.ndarray,
                                  machine_speed: float, cfg: dict) -> bool:
    """The machine drives (:func:`is_moving`) while some actor behind its middle
    (``ahead`` <= 0, m) touches it (:func:`in_contact`): it set off, or drove on, with a
    person at or in its rear half — no collision by the rule above, reported apart."""
    if not is_moving(machine_speed, cfg):
        return False
    return bool(np.any(in_contact(distances, cfg) & (np.asarray(ahead, float) <= 0)))


def is_near_miss(min_distance: float, machine_speed: float, contact: bool,
                 cfg: dict) -> bool:
    """A near miss: the machine, moving (:func:`is_moving`), has a body within
    ``reward.near_miss_distance`` (m, strictly closer) but none touching it (``contact``:
    any :func:`in_contact`; touching while moving is a collision or a contact while driving
    away, not a miss). A person closing in on a machine that stands still is no near miss
    of the machine's; a contact then is counted apart (:func:`is_contact_while_stopped`)."""
    return (not contact and is_moving(machine_speed, cfg)
            and min_distance < cfg["reward"]["near_miss_distance"])


def near_miss_weight(min_distance: float, cfg: dict) -> float:
    """0 beyond ``near_miss_distance``, rising linearly to 1 at contact: the reward's term,
    whatever the machine's speed (keep clear), unlike the :func:`is_near_miss` count."""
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
