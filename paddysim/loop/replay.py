"""Replay: a tracker on a recorded run's ``det.txt`` (with its features), scored against
the run's ground truth — no world, no rendering, no detector.

``paddysim run scenario S --replay RUN_DIR`` and ``paddysim sweep --replay RUN_DIR…`` use
:func:`replay_run`. The live stack fed its tracker with the detections as ``det.txt``
records them (:func:`perception.mot_io.as_recorded`), so with the same tracker settings a
replay writes the same ``tracks.txt`` byte for byte (and the same ``det.txt``, ``gt.txt``
and ``gt.jsonl``). Plug-in trackers get ``image=None``; a tracker that needs the camera's
pose per frame (ego-motion) gets none either.

A recorded run folder must hold ``scenario.yaml``, ``gt.jsonl``, ``det.txt`` and
``report.json``; anything missing or malformed is an InputError naming the file.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from paddysim.loop.run_folder import RunFolder
from paddysim.loop.stage import FrameResult
from paddysim.sensors.groundtruth import GroundTruth
from perception.errors import InputError
from perception.mot_io import recorded_detections
from perception.plugins import with_plugin_record
from perception.stack import timing_ms
from perception.tracking.registry import build_tracker

REQUIRED = ("scenario.yaml", "gt.jsonl", "det.txt", "report.json")


@dataclass(frozen=True)
class ReplayFrame:
    """A recorded frame: its index (from 0); no image."""

    index: int
    rgb: None = None


class RecordedRun:
    """A run folder as recorded: scenario, frame count, ground truth, detections (read and
    checked by :class:`paddysim.loop.run_folder.RunFolder`)."""

    def __init__(self, run_dir: str | Path) -> None:
        folder = RunFolder(run_dir, "--replay")
        self.dir = folder.dir
        folder.require(REQUIRED, "not a recorded run with perception (a run of `paddysim "
                       "run scenario …` with a detector writes them)")
        self.scenario = folder.scenario()
        report = folder.report()
        self.frames = folder.frames
        rows = folder.detections(self.frames)
        self._dets, self._feats = recorded_detections(rows)
        self._frame_of_row = rows[:, 0]
        self._gts = {frame: [GroundTruth.from_json(r) for r in records]
                     for frame, records in folder.ground_truth(self.frames).items()}
        self.recorded_settings = _recorded_settings(report)

    def detections(self, frame_no: int) -> tuple[np.ndarray, np.ndarray | None]:
        """Frame ``frame_no`` (from 1): ``(N, 6)`` float64 x1, y1, x2, y2, score, class and
        ``(N, D)`` float32 features (None when the run recorded none)."""
        a, b = (int(k) for k in np.searchsorted(self._frame_of_row, (frame_no, frame_no + 1)))
        return self._dets[a:b], None if self._feats is None else self._feats[a:b]

    @property
    def has_features(self) -> bool:
        """Whether det.txt carries appearance features (columns 11 on)."""
        return self._feats is not None

    def ground_truth(self, frame_no: int) -> list[GroundTruth]:
        return self._gts.get(frame_no, [])


def _recorded_settings(report: object) -> dict:
    """The ``detector`` and ``encoder`` groups of the run's ``perception.settings`` ({} for
    a run recorded before reports carried them)."""
    perception = report.get("perception") if isinstance(report, dict) else None
    settings = perception.get("settings") if isinstance(perception, dict) else None
    if not isinstance(settings, dict):
        return {}
    return {k: settings[k] for k in ("detector", "encoder") if isinstance(settings.get(k), dict)}


class RecordedSource:
    """The frames of a recorded run (a :class:`paddysim.loop.sources.FrameSource`, no images)."""

    has_images = False

    def __init__(self, run: RecordedRun) -> None:
        self.run = run

    def frame_limit(self, n: int) -> int:
        return min(n, self.run.frames)

    def frames(self, n: int) -> Iterator[tuple[Any, list]]:
        for k in range(n):
            yield ReplayFrame(k), self.run.ground_truth(k + 1)

    def timing(self) -> dict[str, float]:
        return {"replay": True}

    def close(self) -> None:
        pass


class ReplayStage:
    """A :class:`paddysim.loop.stage.PerceptionStage`: the tracker on the recorded detections."""

    overlapped = False

    def __init__(self, run: RecordedRun, tracker_config: dict) -> None:
        self.run = run
        self.tracker = build_tracker(tracker_config["kind"], tracker_config)
        if self.tracker is None:
            raise InputError("--replay: needs a tracker (tracker.kind is none)")
        self.info = {"detector": f"replay:{run.dir.name}",
                     "encoder": "recorded" if run.has_features else "constant",
                     "tracker": self.tracker.name}
        # report.json's perception.settings: the recorded run's detector and encoder (when
        # it recorded them) and the tracker that ran here
        self.settings = {**run.recorded_settings,
                         "tracker": with_plugin_record("tracker", tracker_config),
                         "replay": str(run.dir)}
        self._track_s: list[float] = []

    def submit(self, frame: ReplayFrame, gts: list) -> list[tuple]:
        dets, feats = self.run.detections(frame.index + 1)
        t0 = time.perf_counter()
        tracks = self.tracker.update(dets, feats, None)
        self._track_s.append(time.perf_counter() - t0)
        return [(frame, gts, FrameResult(dets, tracks, feats))]

    def flush(self) -> list[tuple]:
        return []

    def timing_ms(self) -> dict[str, float]:
        return timing_ms({"track": self._track_s})

    def close(self) -> None:
        pass


def check_scenario(run: RecordedRun, name: str) -> None:
    """InputError unless ``name`` (a scenario name or file) is the run's scenario."""
    if Path(name).stem != run.scenario.name:
        raise InputError(f"--replay {run.dir}: the run was recorded from scenario "
                         f"{run.scenario.name!r}, not {name!r}")


def replay_run(run_dir: str | Path, out_dir: str | Path, config: dict, options=None,
               scenario_name: str | None = None, overwrite: bool = False) -> dict:
    """Replay the recorded run ``run_dir`` with the perception ``config`` (its ``tracker``
    group) into ``out_dir`` (``overwrite``: as :func:`paddysim.loop.runner.run`); returns
    the report (also in report.json)."""
    from paddysim.loop import runner

    run = RecordedRun(run_dir)
    if scenario_name is not None:
        check_scenario(run, scenario_name)
    if Path(out_dir).resolve() == run.dir.resolve():
        raise InputError(f"--out {out_dir}: is the recorded run itself; choose another folder")
    options = options or runner.RunOptions()
    options.video = False
    stage = ReplayStage(run, config["tracker"])
    return runner.run(run.scenario, out_dir, options, stage, source=RecordedSource(run),
                      overwrite=overwrite)
