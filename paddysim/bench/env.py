"""``paddysim bench env``: PaddyAvoid-v0 steps per second.

- ``single``: one env, ``obs="ground_truth"``, rendering off, pinned to one CPU core, the
  machine driving at cruise speed (``always_go``) on ``crossing_farmer``; steps/s counts
  ``step`` calls only (resets timed apart), and with resets included; ``steps_per_cpu_s``
  divides by the process's CPU time instead, which stays meaningful on a loaded machine
  (wall-clock rates there count other processes' time slices). Goal: >= 2,000 steps/s.
- ``sync`` / ``async``: ``gymnasium.vector.SyncVectorEnv`` and ``AsyncVectorEnv`` with 2
  envs (autoreset included), total env steps per second, and the scaling over ``single``.
- ``pem``: as ``single`` with ``obs="pem"`` (tracks-like observations sampled through the
  shipped perception error model). Goal: >= 1,500 steps/s.
- ``tracks``: one env with ``obs="tracks"`` (rendering, detector, deep SORT: the mode the
  error-model and benchmark work spend their compute in). Goal: >= 25 steps/s.
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym
import numpy as np

from paddysim.bench.common import emit, machine

GOAL_STEPS_PER_S = 2000.0
GOAL_PEM_STEPS_PER_S = 1500.0
GOAL_TRACKS_STEPS_PER_S = 25.0
SCENARIO = "crossing_farmer"


def _make(obs: str = "ground_truth"):
    from paddysim.envs.paddy_avoid import PaddyAvoidEnv

    return PaddyAvoidEnv(scenario=SCENARIO, obs=obs)


def single(steps: int, obs: str = "ground_truth") -> dict:
    env = _make(obs)
    action = np.array([env.cruise_speed, 0.0], np.float32)
    step_time, step_cpu, resets, reset_times = 0.0, 0.0, 0, []
    env.reset(seed=0)
    t_all = time.perf_counter()
    for _ in range(steps):
        t0, c0 = time.perf_counter(), time.process_time()
        _, _, terminated, truncated, _ = env.step(action)
        step_time += time.perf_counter() - t0
        step_cpu += time.process_time() - c0
        if terminated or truncated:
            t1 = time.perf_counter()
            env.reset()
            reset_times.append(time.perf_counter() - t1)
            resets += 1
    total = time.perf_counter() - t_all
    env.close()
    return {"steps": steps, "steps_per_s": round(steps / step_time, 1),
            "steps_per_cpu_s": round(steps / max(step_cpu, 1e-9), 1),
            "steps_per_s_with_resets": round(steps / total, 1), "resets": resets,
            "reset_ms": round(1000 * float(np.median(reset_times)), 1) if reset_times
            else None, "world_steps_per_env_step": None}


def vector(kind: str, steps: int, n: int = 2) -> dict:
    cls = gym.vector.SyncVectorEnv if kind == "sync" else gym.vector.AsyncVectorEnv
    venv = cls([_make for _ in range(n)])
    try:
        venv.reset(seed=0)
        actions = np.tile(np.array([0.7, 0.0], np.float32), (n, 1))
        for _ in range(5):  # warm-up (workers start, first resets)
            venv.step(actions)
        t0 = time.perf_counter()
        for _ in range(steps):
            venv.step(actions)
        elapsed = time.perf_counter() - t0
    finally:
        venv.close()
    return {"envs": n, "vector_steps": steps, "steps_per_s": round(n * steps / elapsed, 1)}


def tracks(steps: int) -> dict:
    """One env with real perception every step: steps/s after three warm-up steps (the
    stack's first calls), and the median ms per step."""
    env = _make("tracks")
    action = np.array([env.cruise_speed, 0.0], np.float32)
    env.reset(seed=0)
    for _ in range(3):
        env.step(action)
    times = []
    t0 = time.perf_counter()
    for _ in range(steps):
        t = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
        times.append(time.perf_counter() - t)
    elapsed = time.perf_counter() - t0
    detector = env.perception.kind
    env.close()
    rate = steps / elapsed
    return {"steps": steps, "steps_per_s": round(rate, 2),
            "median_ms_per_step": round(1000 * float(np.median(times)), 2),
            "detector": detector, "goal_steps_per_s": GOAL_TRACKS_STEPS_PER_S,
            "met": rate >= GOAL_TRACKS_STEPS_PER_S}


def main(args: argparse.Namespace) -> int:
    steps = args.repeats or 3000
    cpus = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    if cpus:
        os.sched_setaffinity(0, {cpus[-1]})
    try:
        one = single(steps)
        pem = single(steps, "pem")
    finally:
        if cpus:
            os.sched_setaffinity(0, set(cpus))
    probe = _make()
    one["world_steps_per_env_step"] = probe.substeps
    one["agent_hz"] = round(1.0 / probe.dt, 2)
    probe.close()
    sync = vector("sync", max(steps // 4, 50))
    asyn = vector("async", max(steps // 4, 50))
    result = {
        "benchmark": "env",
        "scenario": SCENARIO,
        "single": one,
        "pem": {**pem, "goal_steps_per_s": GOAL_PEM_STEPS_PER_S,
                "met": pem["steps_per_s"] >= GOAL_PEM_STEPS_PER_S},
        "sync_2": sync,
        "async_2": asyn,
        "scaling": {"sync_over_single": round(sync["steps_per_s"] / one["steps_per_s"], 3),
                    "async_over_single": round(asyn["steps_per_s"] / one["steps_per_s"], 3)},
        "tracks": tracks(max(steps // 50, 20)),
        "goal": {"single_steps_per_s": GOAL_STEPS_PER_S,
                 "met": one["steps_per_s"] >= GOAL_STEPS_PER_S},
        "machine": machine(),
    }
    return emit(result, args.json_out)
