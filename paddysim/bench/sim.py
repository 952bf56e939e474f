"""``paddysim bench sim``: render FPS of the full field at 640x480, with and without
reflections, and the physics/actor step time.

The scene: the default field (seedlings on the passes beside the machine, with level of
detail), four farmers and two buffaloes in view, the machine driving. Each frame is one
``getCameraImage`` (colour, depth, segmentation) plus the image effects, with the bodies
outside the camera frustum parked and the EGL plugin's shadow-map pass off (it shows
nothing here; ``shadow_pass`` in the JSON says whether it could be switched off); ground
truth is timed separately. Goal: render and ground truth at >= 35 FPS with the full
field and reflections on 2 CPU cores.
``conditions`` prices the scene conditions (:mod:`paddysim.sensors.conditions`): render
FPS of the same scene without a ``conditions`` block and with each preset.

``layers`` prices what the renderer draws, for one pose of the same scene: the raw
``getCameraImage`` (no image effects) with the layers of :data:`LAYERS` taken away one by
one (each state lacks its layer and every one before it; hidden parts parked as the sim
parks them, seedling tiles removed as the LOD removes them), down to the empty frame,
whose time is the renderer's fixed cost (clearing, reading back and the plugin's copies);
each state with and without the segmentation pass. The states are timed going down and
again coming back up, so that a drift of the host's load falls on both ends; the figure
is the median over both.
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
from paddysim.world.body import HIDDEN_Z
from paddysim.world.bullet import p
from paddysim.world.field import FieldConfig
from paddysim.world.world import World

GOAL_FPS = 35.0  # render and ground truth, with reflections
LAYERS = ("mirrored_parts", "actors", "seedlings", "bunds_and_trees", "water", "machine")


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


class _NoView:
    """A frustum that sees nothing: the seedling LOD then removes every tile."""

    def spheres_visible(self, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
        return np.zeros(len(centres), bool)


def _layer_switches(world: World) -> dict[str, tuple]:
    """Per layer of :data:`LAYERS`, (hide, show): callables that take it out of the
    scene and put it back as it was."""
    kw = dict(physicsClientId=world.session.client)

    def parked(uids: list[int]) -> tuple:
        poses = [p.getBasePositionAndOrientation(u, **kw) for u in uids]

        def hide() -> None:
            for u in uids:
                p.resetBasePositionAndOrientation(u, [0.0, 0.0, HIDDEN_Z], [0, 0, 0, 1], **kw)

        def show() -> None:
            for u, (pos, quat) in zip(uids, poses, strict=True):
                p.resetBasePositionAndOrientation(u, pos, quat, **kw)
        return hide, show

    field = world.field
    pose = world.camera_pose()
    frustum = world.camera.frustum(pose)
    bodies = [world.machine_body, *(a.body for a in world.actors)]
    return {
        "mirrored_parts": parked([u for b in bodies for u in b.mirror_uids]),
        "actors": parked([u for a in world.actors for u in a.body.uids]),
        "seedlings": (lambda: field.update_lod(pose[:2, 3], _NoView()),
                      lambda: field.update_lod(pose[:2, 3], frustum)),
        "bunds_and_trees": parked([*field.bund_uids, *field.scenery_uids]),
        "water": parked([field.water_uid]),
        "machine": parked(list(world.machine_body.uids)),
    }


def measure_layers(frames: int) -> dict:
    """The raw render's ms by layer (see the module docstring): ``full_ms`` and
    ``empty_ms`` (the fixed cost), each layer's ``added_ms`` with and without the
    segmentation pass, and the segmentation pass's ms in the full and the empty scene."""
    world = World(bench_scenario(True))
    try:
        for _ in range(30):  # the actors walk into their places; caches fill
            world.step()
            world.render()
        pose = world.camera_pose()
        camera = world.camera
        switches = _layer_switches(world)
        times: dict[tuple[int, bool], list[float]] = {}

        def time_state(state: int) -> None:
            for seg in (True, False):
                ms = median_ms(lambda seg=seg: camera.capture(pose, seg), frames, warmup=2)
                times.setdefault((state, seg), []).append(ms)

        time_state(0)
        for k, layer in enumerate(LAYERS, start=1):  # going down...
            switches[layer][0]()
            time_state(k)
        for k in range(len(LAYERS) - 1, -1, -1):  # ...and back up
            switches[LAYERS[k]][1]()
            time_state(k)
        ms = {key: float(np.median(v)) for key, v in times.items()}
        last = len(LAYERS)

        def added(seg: bool) -> dict[str, float]:
            return {layer: round(ms[k - 1, seg] - ms[k, seg], 2)
                    for k, layer in enumerate(LAYERS, start=1)}
        return {
            "order": list(LAYERS),
            "full_ms": round(ms[0, True], 2),
            "full_ms_without_segmentation": round(ms[0, False], 2),
            "empty_ms": round(ms[last, True], 2),
            "empty_ms_without_segmentation": round(ms[last, False], 2),
            "added_ms": added(True),
            "added_ms_without_segmentation": added(False),
            "segmentation_pass_ms": {"full": round(ms[0, True] - ms[0, False], 2),
                                     "empty": round(ms[last, True] - ms[last, False], 2)},
            "frames_per_state": frames,
        }
    finally:
        world.close()


def main(args: argparse.Namespace) -> int:
    frames = args.repeats or 60
    with_refl, step_ms = measure(True, frames)
    without_refl, _ = measure(False, frames)
    looks = measure_conditions(frames)
    layers = measure_layers(max(5, frames // 3))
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
        "layers": layers,
        "goal": {"render_and_gt_fps_with_reflections": GOAL_FPS,
                 "met": with_refl["render_and_gt_fps"] >= GOAL_FPS},
        "machine": machine(),
    }
    return emit(result, args.json_out)
