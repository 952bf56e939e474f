"""``paddysim bench sim``: render FPS of the full field at 640x480, with and without
reflections, and the physics/actor step time.

The scene: the default field (seedlings on the passes beside the machine, with level of
detail), four farmers and two buffaloes in view, the machine driving. Each frame is one
``getCameraImage`` (colour, depth, segmentation) plus the image effects, with the bodies
outside the camera frustum parked and the EGL plugin's shadow-map pass off (it shows
nothing here; ``shadow_pass`` in the JSON says whether it could be switched off); ground
truth is timed separately. Goal: >= 25 FPS with the full field and reflections on 2 CPU cores.
``conditions`` prices the scene conditions (:mod:`paddysim.sensors.conditions`): render
FPS of the same scene without a ``conditions`` block and with each preset.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from paddysim.bench.common import emit, machine, median_ms
from paddysim.scenario.loader import Scenario
from paddysim.scenario.schema import SCHEMA, _Validator
from paddysim.sensors import groundtruth
from paddysim.sensors.conditions import PRESETS
from paddysim.world.field import FieldConfig
from paddysim.world.world import World

GOAL_FPS = 25.0


def bench_scenario(reflections: bool, width: int = 640, height: int = 480,
                   conditions: dict | None = None) -> Scenario:
    actors = [
        {"kind": "farmer", "start": [9.0, -2.0], "heading": 90,
         "script": [{"walk_to": [9.0, 6.0], "speed": 0.9}]},
        {"kind": "farmer", "start": [14.0, 3.0], "posture": "bend",
         "script": [{"posture": "bend", "for": 100.0}]},
        {"kind": "farmer", "start": [20.0, -4.0], "script": [{"wander": {"radius": 2.0}}]},
        {"kind": "farmer", "start": [6.0, 2.5], "script": [{"posture": "squat", "for": 100.0}]},
        {"kind": "buffalo", "start": [16.0, -6.0], "heading": 60,
         "script": [{"walk_to": [20.0, 2.0], "speed": 0.6}]},
        {"kind": "buffalo", "start": [25.0, 5.0], "script": [{"posture": "graze", "for": 99.0}]},
    ]
    raw = {"seed": 3, "duration": 60.0, "actors": actors,
           "camera": {"width": width, "height": height},
           "field": {"reflections": reflections, "ripples": reflections}}
    if conditions is not None:
        raw["conditions"] = conditions
    return Scenario("bench_sim", __file__, _Validator("bench", {}).mapping(raw, SCHEMA, ()))


def measure(reflections: bool, frames: int) -> dict:
    world = World(bench_scenario(reflections))
    try:
        steps_per_frame = max(1, round(1.0 / world.scenario.data["camera"]["rate"] / world.dt))

        def advance_and_render():
            for _ in range(steps_per_frame):
                world.step()
            return world.render()

        frame_ms = median_ms(advance_and_render, frames, warmup=30)  # 30: effect caches fill
        step_ms = median_ms(world.step, 300, warmup=10)
        frame = world.render()
        gt_ms = median_ms(lambda: groundtruth.compute(frame, world.actors, world.uid_to_actor),
                          30)
        render_only = frame_ms - steps_per_frame * step_ms
        gts = groundtruth.compute(frame, world.actors, world.uid_to_actor)
        return {
            "render_ms": round(render_only, 2),
            "render_fps": round(1000.0 / render_only, 2),
            "gt_ms": round(gt_ms, 2),
            "render_and_gt_fps": round(1000.0 / (render_only + gt_ms), 2),
            "actors_in_view": sum(1 for g in gts if g.visible_box is not None),
            "seedling_tiles_live": world.field.live_tiles,
            "seedling_tiles_total": world.field.tile_count,
            "egl": world.session.egl,
            "shadow_pass": world.session.shadow_pass,  # the EGL plugin's (see egl_shadow.py)
        }, step_ms
    finally:
        world.close()


def measure_conditions(frames: int, warmup: int = 30) -> dict:
    """Render FPS (reflections on) with no conditions block and with each preset, the
    frames of each world timed interleaved so that a change in the host's load falls
    on all of them alike; the render's median ms and FPS, and the ms a preset adds."""
    looks = {"none": None, **{name: {"preset": name} for name in PRESETS}}
    worlds = {name: World(bench_scenario(True, conditions=block))
              for name, block in looks.items()}
    try:
        times: dict[str, list[float]] = {name: [] for name in worlds}
        for k in range(warmup + frames):  # warm-up frames: the effect caches fill
            for name, world in worlds.items():
                world.step()
                t0 = time.perf_counter()
                world.render()
                if k >= warmup:
                    times[name].append((time.perf_counter() - t0) * 1000.0)
        ms = {name: float(np.median(t)) for name, t in times.items()}
        return {name: {"render_ms": round(m, 2), "render_fps": round(1000.0 / m, 2),
                       "added_ms": round(m - ms["none"], 2)} for name, m in ms.items()}
    finally:
        for world in worlds.values():
            world.close()


def main(args: argparse.Namespace) -> int:
    frames = args.repeats or 60
    with_refl, step_ms = measure(True, frames)
    without_refl, _ = measure(False, frames)
    looks = measure_conditions(frames)
    result = {
        "benchmark": "sim",
        "size": "640x480",
        "field_m": list(FieldConfig().size),
        "with_reflections": with_refl,
        "without_reflections": without_refl,
        "sim_step_ms": round(step_ms, 4),
        # render FPS with reflections, without a conditions block and with each preset
        "conditions": {name: look["render_fps"] for name, look in looks.items()},
        "conditions_detail": looks,
        "goal": {"render_fps_with_reflections": GOAL_FPS,
                 "met": with_refl["render_fps"] >= GOAL_FPS},
        "machine": machine(),
    }
    return emit(result, args.json_out)
