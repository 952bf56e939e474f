"""Evaluate a policy over seeded episodes: collisions, contacts with a stopped machine,
near misses, the gap kept, time to finish, and the perception gap (the same policy and seeds
with obs="tracks" minus obs="ground_truth").

Episode ``i`` is ``env.reset(seed=first_seed + i)`` in every observation mode, so both modes
see the same randomised scenarios (actor starts, speeds, delays) and the same world noise.

Every distance is the gap between the bodies (m, machine parts to actor parts, 0 on
contact; ``info["min_distance"]``). What each outcome means, per episode:

- ``collision``: a body within ``collision.safety_radius`` while the machine drives towards
  it (at ``collision.min_speed`` or more) — the episode ends there;
- ``contact_while_stopped``: a body within the safety radius of the machine standing still
  (slower than ``collision.min_speed``): a person who walked into it, or one it stopped
  against. Not a collision — the machine did stop — but not a clean pass either: it is
  counted on its own (``contact_while_stopped_rate``) and never hidden in another figure;
- ``contact_while_driving_away``: a body behind the machine's middle within the safety
  radius while the machine moves: it set off, or drove on, with a person at or in its rear
  half (for instance one still walking through it). No collision by the rule above, but
  the machine moved while touching someone: counted on its own, worse than a near miss;
- ``near_miss``: a body closer than ``reward.near_miss_distance`` while the machine moved
  (``min_distance_moving_m``), with no contact while moving (no collision, no contact while
  driving away: those are counted as what they are, not as misses). A person closing in on
  a stopped machine is not the machine's near miss; a safety engineer reads the machine's
  clearance from ``near_miss_rate`` and the people who still reached it from
  ``contact_while_stopped_rate``. One episode can be both: the machine crept within the
  near-miss distance, stopped, and was then walked into;
- ``contact``: any contact at all (a collision or a contact while stopped or while driving
  away).

``min_distance_m`` is the smallest gap over the episode whatever the machine did (0 when a
body touched it); ``min_distance_moving_m`` the smallest while it moved (None if it never
did). Both are exact within ``near_miss_distance`` + 1 m, lower bounds beyond (see
:meth:`paddysim.world.world.World.min_distances`); None when the scenario has no actor.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from paddysim.envs import policies
from paddysim.envs.paddy_avoid import PaddyAvoidEnv


def _metres(d: float) -> float | None:
    """A distance for the JSON: rounded to the millimetre, None when not finite."""
    return round(float(d), 3) if math.isfinite(d) else None


def run_episode(env: PaddyAvoidEnv, policy: policies.Policy, seed: int) -> dict:
    """One episode; returns its outcome (the keys of the module docstring)."""
    obs, info = env.reset(seed=seed)
    policy.reset()
    near_distance = env.config["reward"]["near_miss_distance"]
    total, steps, near_events, was_near = 0.0, 0, 0, False
    d_min = info["min_distance"]
    d_moving = info["min_distance"] if info["moving"] else math.inf
    stopped_contact, contact = info["contact_while_stopped"], info["contact"]
    leaving_contact = info["contact_while_driving_away"]
    while True:
        obs, r, terminated, truncated, info = env.step(policy(obs))
        total += r
        steps += 1
        d_min = min(d_min, info["min_distance"])
        if info["moving"]:
            d_moving = min(d_moving, info["min_distance"])
        stopped_contact |= info["contact_while_stopped"]
        leaving_contact |= info["contact_while_driving_away"]
        contact |= info["contact"]
        if info["near_miss"] and not was_near:
            near_events += 1
        was_near = info["near_miss"]
        if terminated or truncated:
            break
    collision = bool(info["collision"])
    return {"seed": seed, "collision": collision, "reached_goal": info["reached_goal"],
            "truncated": bool(truncated), "time_s": round(info["t"], 3),
            "min_distance_m": _metres(d_min),
            "min_distance_moving_m": _metres(d_moving),
            "contact_while_stopped": bool(stopped_contact),
            "contact_while_driving_away": bool(leaving_contact),
            "contact": bool(contact or collision),
            "near_miss": _near_miss(collision, leaving_contact, d_moving, near_distance),
            "near_miss_events": near_events,
            "return": round(total, 3), "steps": steps}


def _near_miss(collision: bool, leaving_contact: bool, moving_gap: float | None,
               near_miss_distance: float) -> bool:
    """The episode's near miss: closer than ``near_miss_distance`` (m) while moving, with
    no contact while moving (module docstring)."""
    return bool(not collision and not leaving_contact and moving_gap is not None
                and moving_gap < near_miss_distance)


def _mean(values: list) -> float | None:
    """The mean of the values that are not None (3 decimals), None when there are none."""
    kept = [v for v in values if v is not None]
    return round(float(np.mean(kept)), 3) if kept else None


def summarize(episodes: list[dict], near_miss_distance: float) -> dict:
    """Counts and rates over the episodes of :func:`run_episode`. A near-miss episode came
    closer than ``near_miss_distance`` (m) while the machine moved, with no contact while
    it moved; contacts with the stopped machine are counted apart (module docstring)."""
    n = len(episodes)
    collided = [e for e in episodes if e["collision"]]
    finished = [e for e in episodes if e["reached_goal"]]
    near = [e for e in episodes if _near_miss(e["collision"], e["contact_while_driving_away"],
                                              e["min_distance_moving_m"], near_miss_distance)]
    stopped_contact = [e for e in episodes if e["contact_while_stopped"]]
    leaving_contact = [e for e in episodes if e["contact_while_driving_away"]]
    contact = [e for e in episodes if e["contact"]]

    def rate(k: int) -> float | None:
        return round(k / n, 4) if n else None

    return {
        "episodes": n,
        "collisions": len(collided),
        "collision_rate": rate(len(collided)),
        "contacts_while_stopped": len(stopped_contact),
        "contact_while_stopped_rate": rate(len(stopped_contact)),
        "contacts_while_driving_away": len(leaving_contact),
        "contact_while_driving_away_rate": rate(len(leaving_contact)),
        "contact_rate": rate(len(contact)),
        "near_miss_episodes": len(near),
        "near_miss_rate": rate(len(near)),
        "finish_rate": rate(len(finished)),
        "mean_time_to_finish_s": round(float(np.mean([e["time_s"] for e in finished])), 3)
        if finished else None,
        "mean_min_distance_m": _mean([e["min_distance_m"] for e in episodes]),
        "mean_min_distance_moving_m": _mean([e["min_distance_moving_m"] for e in episodes]),
        "mean_return": round(float(np.mean([e["return"] for e in episodes])), 3) if n else None,
        "per_episode": episodes,
    }


def evaluate_mode(policy_name: str, obs: str, episodes: int, first_seed: int = 0,
                  config: dict | None = None, progress: Callable[[], None] | None = None
                  ) -> dict:
    """Summary of ``episodes`` episodes of one policy in one observation mode."""
    env = PaddyAvoidEnv(config=config, obs=obs)
    try:
        if policy_name.endswith(".zip"):
            from paddysim.rl.saved import SavedPolicy

            policy = SavedPolicy(env, policy_name)
        else:
            policy = policies.make(policy_name, env)
        results = []
        for i in range(episodes):
            results.append(run_episode(env, policy, first_seed + i))
            if progress is not None:
                progress()
        return summarize(results, env.config["reward"]["near_miss_distance"])
    finally:
        env.close()


def perception_gap(results: dict) -> float | None:
    """collision rate with obs="tracks" minus with obs="ground_truth" (None unless both)."""
    if "tracks" in results and "ground_truth" in results:
        return round(results["tracks"]["collision_rate"]
                     - results["ground_truth"]["collision_rate"], 4)
    return None
