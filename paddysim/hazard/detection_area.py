"""A REDA-style detection-area map of a perception stack: what it sees ahead of the
still machine, cell by cell, for each test target.

``run(settings, config, out, ...)`` draws the trials (:mod:`paddysim.hazard.plan`), packs
them into scenes, renders and perceives the scenes in worker processes
(:mod:`paddysim.hazard.scene`), and writes into ``out`` (staged: nothing is in place until
everything is): ``detection_area.json`` (settings, grid, one record per (cell, target),
zone scores per target) and one heat map per target, ``heatmap_TARGET.png``. The same
settings give the same bytes, whatever the number of workers; the run's timing goes to
``timing.json`` beside them (the only file that differs between two runs).
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from paddysim.hazard.grid import StopZone, zone_scores
from paddysim.hazard.plan import Scene, Settings, Trial, draw_trials, pack, predicted_boxes
from paddysim.hazard.scene import TrialResult
from paddysim.hazard.wilson import trials_for_lower, wilson_lower
from paddysim.world.world import PASS_WIDTH

FORMAT = "paddysim.detection_area/1"
COVER, CONFIRM = 0.99, 0.95  # the zone scores' levels
_SINGLE_THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
                      "MKL_NUM_THREADS": "1"}
_RUNNER = None  # the worker process's SceneRunner


def _init_worker(settings: Settings, trials: list[Trial], config: dict,
                 in_child: bool = False) -> None:
    global _RUNNER
    from paddysim.hazard.scene import SceneRunner

    _RUNNER = SceneRunner(settings, trials, config)
    if in_child:
        from multiprocessing.util import Finalize

        # close the world as the worker exits: PyBullet's EGL plugin would otherwise print
        # its goodbye on the command's stdout
        Finalize(None, _close_worker, exitpriority=10)


def _close_worker() -> None:
    global _RUNNER
    if _RUNNER is not None:
        _RUNNER.close()
    _RUNNER = None


def _run_scenes(scenes: list[Scene]) -> tuple[list[TrialResult], int]:
    """The scenes' trial results and their frames with overlapping targets."""
    assert _RUNNER is not None
    results, overlapping = [], 0
    for scene in scenes:
        got, n = _RUNNER.run(scene)
        results.extend(got)
        overlapping += n
    return results, overlapping


def plan(settings: Settings) -> tuple[list[Trial], list[Scene], np.ndarray]:
    """The trials, the scenes that hold the ones in view, and the predicted boxes."""
    from paddysim.hazard.scene import area_scenario
    from paddysim.sensors.camera import CameraConfig

    cam = area_scenario(settings).data["camera"]
    camera = CameraConfig(width=cam["width"], height=cam["height"], hfov_deg=cam["hfov_deg"],
                          mount_height=cam["mount_height"], pitch_deg=cam["pitch_deg"],
                          rate=cam["rate"])
    trials = draw_trials(settings, camera.rate)
    boxes = predicted_boxes(trials, settings.targets, camera, settings.frames,
                            settings.jitter_deg)
    return trials, pack(trials, boxes, settings.targets, settings), boxes


def perceive(settings: Settings, trials: list[Trial], scenes: list[Scene], config: dict,
             workers: int, progress: Callable[[int], None] | None = None
             ) -> tuple[list[TrialResult], int]:
    """Every scene's trial results, in trial order (``progress(scenes_done)`` as they
    come), and the number of frames in which two targets' amodal boxes overlapped."""
    chunk = 4  # scenes a task: small, so that an interrupt waits for little
    batches = [scenes[k:k + chunk] for k in range(0, len(scenes), chunk)]
    results: list[TrialResult] = []
    overlapping = 0
    if workers <= 1 or len(batches) <= 1:
        _init_worker(settings, trials, config)
        try:
            for batch in batches:
                got, n = _run_scenes(batch)
                results.extend(got)
                overlapping += n
                if progress:
                    progress(len(batch))
        finally:
            _close_worker()
    else:
        import multiprocessing as mp

        saved = {k: os.environ.get(k) for k in _SINGLE_THREAD_ENV}
        os.environ.update(_SINGLE_THREAD_ENV)  # children inherit these at spawn
        pool = ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"),
                                   initializer=_init_worker,
                                   initargs=(settings, trials, config, True))
        try:
            for batch, (got, n) in zip(batches, pool.map(_run_scenes, batches), strict=True):
                results.extend(got)
                overlapping += n
                if progress:
                    progress(len(batch))
        finally:
            # on an error or Ctrl-C the batches not started are dropped, not run
            pool.shutdown(wait=True, cancel_futures=True)
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
    return sorted(results, key=lambda r: r.trial), overlapping


def _round(value: float | None, digits: int = 4) -> float | None:
    return None if value is None or not math.isfinite(value) else round(float(value), digits)


def aggregate(settings: Settings, zone: StopZone, trials: list[Trial],
              results: list[TrialResult], rate: float) -> tuple[list[dict], list[dict], dict]:
    """Per-(cell, target) records, per-target zone scores, and the arrays behind them
    (``{target name: {"p", "lower"}}``, each of ``grid.shape``)."""
    grid = settings.grid
    by_trial = {r.trial: r for r in results}
    rows, cols = grid.shape
    cells: list[dict] = []
    per_target: list[dict] = []
    arrays: dict[str, dict[str, np.ndarray]] = {}
    groups: dict[tuple[int, tuple[int, int]], list[Trial]] = {}
    for t in trials:
        groups.setdefault((t.target, t.cell), []).append(t)
    for ti, target in enumerate(settings.targets):
        n_arr, d_arr, c_arr = (np.zeros((rows, cols), int) for _ in range(3))
        lower = np.zeros((rows, cols))
        for cell in grid.cells():
            group = groups[(ti, cell)]
            got = [by_trial.get(t.index) for t in group]
            det = [r for r in got if r is not None and r.detected]
            conf = [r for r in got if r is not None and r.confirm_frame is not None]
            seen = [r for r in got if r is not None and r.in_image]
            n, k = len(group), len(det)
            lo = wilson_lower(k, n)
            i, j = cell
            n_arr[i, j], d_arr[i, j], c_arr[i, j], lower[i, j] = n, k, len(conf), lo
            x, y = grid.centre(*cell)
            errors = [r.position_error_m for r in det if r.position_error_m is not None]
            cells.append({
                "x": _round(x), "y": _round(y), "target": target.name,
                "planted": y < -PASS_WIDTH / 2,
                "trials": n, "in_image": len(seen), "detected": k,
                "p": _round(k / n), "wilson_lower": _round(lo),
                "confirmed": len(conf), "p_confirmed": _round(len(conf) / n),
                "mean_iou": _round(float(np.mean([r.iou for r in det]))) if det else None,
                "mean_position_error_m": _round(float(np.mean(errors))) if errors else None,
                "median_time_to_confirm_s": _round(float(np.median(
                    [r.confirm_frame / rate for r in conf]))) if conf else None,
                "mean_visibility": _round(float(np.mean([r.visibility for r in seen])))
                if seen else None,
            })
        p = np.where(n_arr > 0, d_arr / np.maximum(n_arr, 1), np.nan)
        arrays[target.name] = {"p": p, "lower": lower}
        per_target.append({"target": target.name, "kind": target.kind,
                           "posture": target.posture, "speed_mps": target.speed,
                           **zone_scores(grid, zone, d_arr, c_arr, n_arr, lower, COVER,
                                         CONFIRM)})
    return cells, per_target, arrays


def run(settings: Settings, zone: StopZone, config: dict, perception_info: dict, out: Path,
        overwrite: bool = False, workers: int = 2, quiet: bool = False) -> Path:
    """Make the map and write it into ``out`` (see the module doc); returns the JSON path."""
    from paddysim.hazard.heatmap import write_heatmap
    from paddysim.loop.pipeline import recorded_settings
    from perception.fileio import staged_dir

    t0 = time.perf_counter()
    trials, scenes, boxes = plan(settings)
    rate = 1.0 / _frame_period(settings)
    t_plan = time.perf_counter() - t0
    bar = _progress(len(scenes), quiet)
    with staged_dir(out, overwrite) as stage:
        t1 = time.perf_counter()
        results, overlapping = perceive(settings, trials, scenes, config, workers,
                           None if bar is None else bar.update)
        t_perceive = time.perf_counter() - t1
        if bar is not None:
            bar.close()
        cells, per_target, arrays = aggregate(settings, zone, trials, results, rate)
        grid = settings.grid
        doc = {
            "format": FORMAT,
            "settings": {
                "targets": [t.name for t in settings.targets], "trials": settings.trials,
                "frames": settings.frames, "frame_rate_hz": rate, "seed": settings.seed,
                "offset": settings.offset, "placement": settings.placement,
                "jitter_deg": settings.jitter_deg, "min_iou": settings.min_iou,
                "looks": {"farmers": settings.pool[0], "buffaloes": settings.pool[1]},
                "stop_zone": zone.to_json(),
                "perception": perception_info,
                "perception_settings": recorded_settings(config),
            },
            "grid": grid.to_json(),
            "counts": {"cells": len(cells), "trials": len(trials),
                       "rendered_trials": len(results), "scenes": len(scenes),
                       "frames": len(scenes) * settings.frames,
                       "frames_with_overlapping_targets": overlapping},
            "zones": {
                "cover": COVER, "confirm": CONFIRM,
                "trials_for_cover": trials_for_lower(COVER),
                "note": ("stop_zone_coverage counts the stopping zone's cells whose Wilson "
                         f"lower bound reaches {COVER}; a cell needs at least "
                         f"{trials_for_lower(COVER)} trials, all detected, for that"),
                "targets": per_target,
            },
            "cells": cells,
        }
        (stage / "detection_area.json").write_text(json.dumps(doc, indent=1) + "\n",
                                                   encoding="utf-8")
        for name, a in arrays.items():
            write_heatmap(stage / f"heatmap_{name}.png", grid, zone,
                          f"{name}: {settings.trials} trial{'s' if settings.trials != 1 else ''} a cell", a["p"], a["lower"])
        wall = time.perf_counter() - t0
        (stage / "timing.json").write_text(json.dumps({
            "wall_s": round(wall, 2), "plan_s": round(t_plan, 2),
            "perceive_s": round(t_perceive, 2), "workers": workers,
            "scenes": len(scenes), "frames": len(scenes) * settings.frames,
            "cells": len(cells), "cells_per_minute": round(60 * len(cells) / wall, 1),
            "load_average": [round(v, 2) for v in os.getloadavg()],
        }, indent=1) + "\n", encoding="utf-8")
        from paddysim.report import write_report_after

        write_report_after(stage, out.name)  # inside the staging folder: it moves with it
    return out / "detection_area.json"


def _frame_period(settings: Settings) -> float:
    from paddysim.hazard.scene import area_scenario

    return 1.0 / float(area_scenario(settings).data["camera"]["rate"])


def _progress(total: int, quiet: bool):
    if quiet or not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="scene", desc="detection-area", smoothing=0.1)
