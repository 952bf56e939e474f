"""Evaluate a policy over seeded episodes: collision rate, near misses, time to finish, and
the perception gap (the same policy and seeds with obs="tracks" minus obs="ground_truth").

Episode ``i`` is ``env.reset(seed=first_seed + i)`` in every observation mode, so both modes
see the same randomised scenarios (actor starts, speeds, delays) and the same world noise.
A near-miss episode is one whose bodies came closer than ``reward.near_miss_distance`` with
no collision (being walked into while standing still counts as one).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from paddysim.envs import policies
from paddysim.envs.paddy_avoid import PaddyAvoidEnv


def run_episode(env: PaddyAvoidEnv, policy: policies.Policy, seed: int) -> dict:
    """One episode; returns its outcome."""
    obs, info = env.reset(seed=seed)
    policy.reset()
    total, steps, d_min, near_events, was_near = 0.0, 0, info["min_distance"], 0, False
    while True:
        obs, r, terminated, truncated, info = env.step(policy(obs))
        total += r
        steps += 1
        d_min = min(d_min, info["min_distance"])
        if info["near_miss"] and not was_near:
            near_events += 1
        was_near = info["near_miss"]
        if terminated or truncated:
            break
    return {"seed": seed, "collision": info["collision"], "reached_goal": info["reached_goal"],
            "truncated": bool(truncated), "time_s": round(info["t"], 3),
            "min_distance_m": round(float(d_min), 3), "near_miss_events": near_events,
            "return": round(total, 3), "steps": steps}


def summarize(episodes: list[dict], near_miss_distance: float) -> dict:
    n = len(episodes)
    collided = [e for e in episodes if e["collision"]]
    finished = [e for e in episodes if e["reached_goal"]]
    near = [e for e in episodes if not e["collision"] and e["min_distance_m"] < near_miss_distance]
    return {
        "episodes": n,
        "collisions": len(collided),
        "collision_rate": round(len(collided) / n, 4) if n else None,
        "near_miss_episodes": len(near),
        "near_miss_rate": round(len(near) / n, 4) if n else None,
        "finish_rate": round(len(finished) / n, 4) if n else None,
        "mean_time_to_finish_s": round(float(np.mean([e["time_s"] for e in finished])), 3)
        if finished else None,
        "mean_min_distance_m": round(float(np.mean([e["min_distance_m"] for e in episodes])), 3)
        if n else None,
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
