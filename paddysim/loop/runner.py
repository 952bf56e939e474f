"""The closed loop of one scenario: step the world, render each camera frame, take its
ground truth, (optionally) run perception on it, and write the run folder.

Run folder (``runs/NAME-STAMP/`` by default): ``scenario.yaml`` (resolved), ``gt.txt``
(MOTChallenge), ``gt.jsonl`` (every ground-truth field, one actor-frame per line),
``video.mp4`` and ``report.json``; perception adds ``det.txt`` and ``tracks.txt``.
A run writes into a hidden staging folder beside its run folder, renamed into place only
when the run completes (:func:`perception.fileio.staged_dir`): a failed or interrupted run
leaves an existing folder exactly as it was and nothing of its own anywhere, and a finished
folder holds only the files of its own run.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

from paddysim.evaluation.scoring import RunRecorder, score_run, write_plots
from paddysim.loop import video
from paddysim.loop.sources import FrameSource, WorldSource
from paddysim.loop.stage import FrameResult, as_stage
from paddysim.scenario import Scenario
from paddysim.util.fileio import check_out_dir, staged_dir
from perception.errors import InputError
from perception.metrics.score import MIN_HEIGHT, MIN_VISIBILITY
from perception.mot_io import detection_lines, gt_line, track_lines
from perception.tracking.registry import threshold_warnings

__all__ = ["FrameResult", "RunOptions", "default_run_dir", "frame_count", "run"]


@dataclass
class RunOptions:
    """What to run and write. ``frames`` wins over the scenario's duration."""

    frames: int | None = None
    video: bool = True
    draw_gt: bool = True
    progress: bool | None = None  # None: a bar when stderr is a terminal
    min_visibility: float = MIN_VISIBILITY  # ground truth below is "don't care" in the scores
    min_height: float = MIN_HEIGHT  # px
    plots: bool = True


def default_run_dir(scenario: Scenario, root: str | Path = "runs", suffix: str = "") -> Path:
    """``runs/NAME-STAMP[SUFFIX]`` (``-1``, ``-2`` … appended while it exists)."""
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    base = Path(root) / f"{scenario.name}-{stamp}{suffix}"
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
        perception=None, source: FrameSource | None = None, overwrite: bool = False) -> dict:
    """Run ``scenario`` into the run folder ``out_dir`` and return the report (also in
    report.json).

    ``perception``: None (ground truth only), a :class:`paddysim.loop.stage.PerceptionStage`
    (inline, overlapped, replay …) or a callable ``(frame, gts) -> FrameResult`` (run
    inline, e.g. a :class:`paddysim.loop.pipeline.PerceptionPipeline`). ``source``: where frames
    and their ground truth come from (default: the world, rendered; a replay passes the
    recorded run's). ``out_dir`` must be absent or empty unless ``overwrite``, which
    replaces it whole once the run is complete (an InputError before any work otherwise).
    """
    options = options or RunOptions()
    stage = as_stage(perception)
    try:
        check_out_dir(out_dir, overwrite)
    except InputError:
        if stage:
            stage.close()  # refused before the run began: free the perception (a worker)
        raise
    with staged_dir(out_dir, overwrite) as work:
        return _run_into(work, scenario, options, stage, perception, source)


def _run_into(out: Path, scenario: Scenario, options: RunOptions, stage, perception,
              source: FrameSource | None) -> dict:
    """The run itself, writing into ``out`` (the staging folder): see :func:`run`."""
    n_frames = frame_count(scenario, options)
    source = source if source is not None else WorldSource(scenario)
    n_frames = source.frame_limit(n_frames)
    # plain writes: the whole staging folder is moved into place only when complete
    (out / "scenario.yaml").write_text(scenario.to_yaml(), encoding="utf-8")
    gt_lines: list[str] = []
    settings = getattr(perception, "settings", None)  # the perception settings, when known
    writers = {name: open(out / name, "w", encoding="utf-8")  # noqa: SIM115
               for name in ("gt.jsonl",) + (("det.txt", "tracks.txt") if stage else ())}
    vid = video.VideoWriter(out / "video.mp4", scenario.data["camera"]["rate"]) \
        if options.video and source.has_images else None
    progress = _Progress(n_frames, options.progress, scenario.name)
    recorder = RunRecorder()

    def emit(frame, gts: list, result: FrameResult | None) -> None:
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

    # where the main process's time goes (seconds, summed): making frames (simulation,
    # render, ground truth), perception (inline: the stack; overlapped: handing frames to
    # the worker and waiting for its results) and output (files, video)
    spent = {"source": 0.0, "perception": 0.0, "output": 0.0}
    tick = time.perf_counter()

    def lap(part: str) -> None:
        """Add the time since the previous lap to ``part``."""
        nonlocal tick
        now = time.perf_counter()
        spent[part] += now - tick
        tick = now

    loop_start = tick
    try:
        for frame, gts in source.frames(n_frames):
            lap("source")
            gt_lines.extend(gt_line(g.frame, g.actor_id, g.box, g.class_id, g.visibility)
                            for g in gts if g.box is not None)
            for g in gts:
                writers["gt.jsonl"].write(json.dumps(g.to_json()) + "\n")
            lap("output")
            done = stage.submit(frame, gts) if stage else [(frame, gts, None)]
            lap("perception")
            for item in done:
                emit(*item)
            lap("output")
        for item in (stage.flush() if stage else []):
            lap("perception")
            emit(*item)
            lap("output")
        loop_s = time.perf_counter() - loop_start
    finally:
        progress.close()
        source.close()
        if stage:
            stage.close()
        for fh in writers.values():
            fh.close()
        if vid is not None:
            vid.close()
    (out / "gt.txt").write_text("\n".join(gt_lines) + ("\n" if gt_lines else ""))
    report = {"scenario": scenario.name, "seed": scenario.seed, "frames": n_frames,
              "timing": {**source.timing(), "e2e_fps": round(n_frames / max(loop_s, 1e-9), 2),
                         "main_ms": {k: round(1000 * v / max(n_frames, 1), 2)
                                     for k, v in spent.items()}}}
    if stage:
        report["timing"].update(stage.timing_ms())
        report["timing"]["overlapped"] = bool(getattr(stage, "overlapped", False))
        report["perception"] = dict(stage.info)
        if settings is not None:
            report["perception"]["settings"] = settings
        scores = score_run(recorder, options.min_visibility, options.min_height,
                           with_tracks=stage.info.get("tracker", "none") != "none")
        report.update(scores)
        report["warnings"] = _tracker_warnings(settings, recorder)
        if options.plots:
            report["plots"] = write_plots(recorder, out, options.min_visibility,
                                          options.min_height)
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    return report


def _tracker_warnings(settings: dict | None, recorder: RunRecorder) -> list[str]:
    """Warnings of a tracker that could hardly use the run's detections (thresholds above
    almost all their scores, or no track at all), each printed as one line to stderr."""
    tracker = settings.get("tracker") if isinstance(settings, dict) else None
    if not isinstance(tracker, dict):
        return []
    dets = recorder.arrays()[1]  # frame, -1, x, y, w, h, score, -1
    found = threshold_warnings(tracker, dets[:, 6], dets[:, 5], dets[:, 0],
                               len(recorder.tracks))
    for line in found:
        print(f"paddysim: warning: {line}", file=sys.stderr)
    return found


def _write_perception(writers: dict, frame_no: int, result: FrameResult) -> None:
    for line in detection_lines(frame_no, result.detections, result.features):
        writers["det.txt"].write(line + "\n")
    for line in track_lines(frame_no, result.tracks):
        writers["tracks.txt"].write(line + "\n")
