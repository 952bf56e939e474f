"""The closed loop of one scenario: step the world, render each camera frame, take its
ground truth, (optionally) run perception on it, and write the run folder.

Run folder (``runs/NAME-STAMP/`` by default): ``scenario.yaml`` (resolved), ``gt.txt``
(MOTChallenge), ``gt.jsonl`` (every ground-truth field, one actor-frame per line),
``video.mp4`` and ``report.json``; perception adds ``det.txt`` and ``tracks.txt``.
Files are written under temporary names and renamed when the run completes, so an
interrupted run leaves no half-written file under a final name.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np

from paddysim import groundtruth, video
from paddysim.camera import Frame
from paddysim.fileio import temp_path_for, write_json_atomic, write_text_atomic
from paddysim.scenario import Scenario
from paddysim.scoring import RunRecorder, score_run, write_plots
from paddysim.world.world import World


@dataclass
class RunOptions:
    """What to run and write. ``frames`` wins over the scenario's duration."""

    frames: int | None = None
    video: bool = True
    draw_gt: bool = True
    progress: bool | None = None  # None: a bar when stderr is a terminal
    min_visibility: float = 0.25  # ground truth below is "don't care" in the scores
    min_height: float = 10.0  # px
    plots: bool = True


@dataclass
class FrameResult:
    """What perception returns for a frame: detections (N, 6) x1, y1, x2, y2, score,
    class (model index) and tracks (objects with track_id, box, centre, class_id)."""

    detections: np.ndarray = field(default_factory=lambda: np.zeros((0, 6), np.float32))
    tracks: list = field(default_factory=list)




def default_run_dir(scenario: Scenario, root: str | Path = "runs") -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    base = Path(root) / f"{scenario.name}-{stamp}"
    out, k = base, 1
    while out.exists():
        out, k = Path(f"{base}-{k}"), k + 1
    return out


def frame_count(scenario: Scenario, options: RunOptions) -> int:
    if options.frames is not None:
        return int(options.frames)
    return max(1, int(round(scenario.duration * scenario.data["camera"]["rate"])))


class _Progress:
    def __init__(self, total: int, enabled: bool | None, label: str) -> None:
        enabled = sys.stderr.isatty() if enabled is None else enabled
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=label, unit="frame", leave=False)

    def update(self) -> None:
        if self.bar is not None:
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run(scenario: Scenario, out_dir: str | Path, options: RunOptions | None = None,
        perception=None) -> dict:
    """Run ``scenario`` into ``out_dir`` and return the report (also in report.json).

    ``perception``: None (ground truth only), a :class:`paddysim.pipeline.PerceptionPipeline`
    (run inline) or a :mod:`paddysim.overlap` stage (e.g. ``OverlappedPerception``).
    """
    from paddysim.overlap import InlinePerception

    options = options or RunOptions()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    n_frames = frame_count(scenario, options)
    write_text_atomic(out / "scenario.yaml", scenario.to_yaml())
    paths = {name: out / name for name in ("gt.txt", "gt.jsonl", "det.txt", "tracks.txt",
                                           "video.mp4")}
    partial = {name: temp_path_for(path) for name, path in paths.items()}
    gt_lines: list[str] = []
    stage = InlinePerception(perception) if callable(perception) else perception
    writers = {name: open(partial[name], "w", encoding="utf-8")  # noqa: SIM115
               for name in ("gt.jsonl",) + (("det.txt", "tracks.txt") if stage else ())}
    vid = video.VideoWriter(partial["video.mp4"], scenario.data["camera"]["rate"]) \
        if options.video else None
    render_s, step_s, gt_s = [], [], []
    period = 1.0 / float(scenario.data["camera"]["rate"])
    progress = _Progress(n_frames, options.progress, scenario.name)
    recorder = RunRecorder()

    def emit(frame: Frame, gts: list, result: FrameResult | None) -> None:
        if result is not None:
            _write_perception(writers, frame.index + 1, result)
            recorder.add(frame.index + 1, gts, result.detections, result.tracks)
        if vid is not None:
            img = frame.rgb.copy()
            if options.draw_gt:
                video.draw_ground_truth(img, gts)
            if result is not None:
                video.draw_detections(img, result.detections)
                video.draw_tracks(img, result.tracks)
            vid.write(img)
        progress.update()

    world = World(scenario)
    loop_start = time.perf_counter()
    try:
        next_frame_t = 0.0
        for _ in range(n_frames):
            while world.t + 1e-9 < next_frame_t:
                t0 = time.perf_counter()
                world.step()
                step_s.append(time.perf_counter() - t0)
            next_frame_t += period
            t0 = time.perf_counter()
            frame = world.render()
            render_s.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            gts = groundtruth.compute(frame, world.actors, world.uid_to_actor)
            gt_s.append(time.perf_counter() - t0)
            gt_lines.extend(g.mot_row() for g in gts if g.box is not None)
            for g in gts:
                writers["gt.jsonl"].write(json.dumps(g.to_json()) + "\n")
            done = stage.submit(frame, gts) if stage else [(frame, gts, None)]
            for item in done:
                emit(*item)
        for item in (stage.flush() if stage else []):
            emit(*item)
        loop_s = time.perf_counter() - loop_start
    finally:
        progress.close()
        world.close()
        if stage:
            stage.close()
        for fh in writers.values():
            fh.close()
        if vid is not None:
            vid.close()
    partial["gt.txt"].write_text("\n".join(gt_lines) + ("\n" if gt_lines else ""))
    for name in list(writers) + ["gt.txt"] + (["video.mp4"] if vid is not None else []):
        partial[name].replace(paths[name])
    report = {
        "scenario": scenario.name, "seed": scenario.seed, "frames": n_frames,
        "timing": {
            "render_fps": round(len(render_s) / max(sum(render_s), 1e-9), 2),
            "render_ms": round(1000 * float(np.median(render_s)), 2),
            "sim_step_ms": round(1000 * float(np.median(step_s)), 4) if step_s else 0.0,
            "gt_ms": round(1000 * float(np.median(gt_s)), 2),
            "e2e_fps": round(n_frames / max(loop_s, 1e-9), 2),
        },
    }
    if stage:
        report["timing"].update(stage.timing_ms())
        report["timing"]["overlapped"] = not isinstance(stage, InlinePerception)
        report["perception"] = {"detector": stage.kind, "encoder": stage.encoder_name,
                                "tracker": getattr(stage, "tracker_kind", "deepsort")
                                if stage.tracker else "none"}
        scores = score_run(recorder, options.min_visibility, options.min_height,
                           with_tracks=stage.tracker is not None)
        report.update(scores)
        if options.plots:
            report["plots"] = write_plots(recorder, out, options.min_visibility,
                                          options.min_height)
    write_json_atomic(out / "report.json", report)
    return report


def _write_perception(writers: dict, frame_no: int, result: FrameResult) -> None:
    for d in result.detections:
        x1, y1, x2, y2, score = (float(v) for v in d[:5])
        writers["det.txt"].write(f"{frame_no},-1,{x1:.2f},{y1:.2f},{x2 - x1:.2f},{y2 - y1:.2f},"
                                 f"{score:.4f},-1,-1,-1\n")
    for t in result.tracks:
        x1, y1, x2, y2 = (float(v) for v in t.box)
        writers["tracks.txt"].write(f"{frame_no},{t.track_id},{x1:.2f},{y1:.2f},{x2 - x1:.2f},"
                                    f"{y2 - y1:.2f},1,-1,-1,-1\n")
