"""A closed-loop run folder as the PEM fit reads it.

Reads ``gt.jsonl`` (every actor that projects into a frame: visible box, amodal box,
visibility, distance from the camera, class, posture), ``det.txt`` and ``tracks.txt``
(MOTChallenge, frames from 1), the camera's height and rate from ``scenario.yaml`` and, when
there, the frame count from ``report.json``, all through the one run-folder reader
(:class:`paddysim.loop.run_folder.RunFolder`). A missing or malformed file is an
:class:`perception.errors.InputError` naming it, the line and the field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from paddysim.loop.run_folder import RunFolder
from perception.mot_io import MotRows, read_dets


@dataclass
class Run:
    """One run folder: per frame the ground truth records, detections and tracks."""

    path: Path
    frames: int
    rate: float  # Hz, camera frames per second
    camera_height: float  # m
    width: int
    height: int
    gt: dict[int, list[dict]] = field(default_factory=dict)  # frame → records
    dets: dict[int, np.ndarray] = field(default_factory=dict)  # frame → (N, 5) xyxy, conf
    tracks: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)  # ids, xyxy

    def ground_range(self, record: dict) -> float:
        """m: horizontal distance from the camera to the record's ground point."""
        d = float(record["distance"])
        return math.sqrt(max(d * d - self.camera_height ** 2, 0.0))


PEM_FIELDS = ("frame", "actor_id", "class_name", "amodal_box", "visibility", "distance",
              "posture")
"""The ``gt.jsonl`` fields the fit reads (``visible_box`` too, when present)."""


def _per_frame_boxes(rows: MotRows) -> tuple[dict[int, np.ndarray], np.ndarray]:
    """(frame → the ``(N,)`` row indices of that frame, file order; ``(rows, 4)`` x1, y1,
    x2, y2 px of every row)."""
    xyxy = np.c_[rows.box[:, 0], rows.box[:, 1], rows.box[:, 0] + rows.box[:, 2],
                 rows.box[:, 1] + rows.box[:, 3]]
    return {int(f): np.flatnonzero(rows.frame == f) for f in np.unique(rows.frame)}, xyxy


def load_run(path: str | Path) -> Run:
    """Read the run folder ``path`` (through :class:`paddysim.loop.run_folder.RunFolder`)."""
    folder = RunFolder(path, "RUN_DIR")
    folder.require(("scenario.yaml", "gt.jsonl", "det.txt", "tracks.txt"),
                   "not a run folder `pem fit` can read (run `paddysim run scenario NAME "
                   "--out DIR` to make one)")
    cam = folder.scenario().data["camera"]
    run = Run(folder.dir, 0, float(cam["rate"]), float(cam["mount_height"]),
              int(cam["width"]), int(cam["height"]))
    run.gt = folder.ground_truth(required=PEM_FIELDS)
    det, trk = read_dets(folder.dir / "det.txt"), folder.tracks()
    where, xyxy = _per_frame_boxes(det)
    for f, k in where.items():
        run.dets[f] = np.c_[xyxy[k], det.conf[k]]
    where, xyxy = _per_frame_boxes(trk)
    for f, k in where.items():
        run.tracks[f] = (trk.id[k], xyxy[k])
    frames = [*run.gt, *run.dets, *run.tracks]
    n = folder.frames if folder.has("report.json") else 0
    run.frames = max([n, *frames]) if frames or n else 0
    return run
