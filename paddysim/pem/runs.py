"""A closed-loop run folder as the PEM fit reads it.

Reads ``gt.jsonl`` (every actor that projects into a frame: visible box, amodal box,
visibility, distance from the camera, class, posture), ``det.txt`` and ``tracks.txt``
(MOTChallenge, frames from 1), and the camera's height and rate from ``scenario.yaml``.
A missing or malformed file is an :class:`perception.errors.InputError` naming it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from perception.errors import InputError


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


def _mot(path: Path, min_cols: int) -> np.ndarray:
    if not path.is_file():
        raise InputError(f"{path}: missing (a run folder needs gt.jsonl, det.txt and "
                         "tracks.txt: run `paddysim run scenario NAME --out DIR`)")
    rows = []
    for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip():
            continue
        try:
            values = [float(v) for v in line.split(",")[:min_cols]]
        except ValueError:
            raise InputError(f"{path}, line {i}: not a MOTChallenge row ({line[:60]!r})") \
                from None
        if len(values) < min_cols:
            raise InputError(f"{path}, line {i}: expected at least {min_cols} columns")
        rows.append(values)
    return np.array(rows, float).reshape(-1, min_cols)


def load_run(path: str | Path) -> Run:
    """Read the run folder ``path``."""
    path = Path(path)
    if not path.is_dir():
        raise InputError(f"{path}: not a run folder")
    scen = path / "scenario.yaml"
    try:
        data = yaml.safe_load(scen.read_text(encoding="utf-8"))
        cam = data["camera"]
        rate, height = float(cam["rate"]), float(cam["mount_height"])
        width, img_h = int(cam["width"]), int(cam["height"])
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError) as err:
        raise InputError(f"{scen}: cannot read the run's camera settings ({err})") from None
    run = Run(path, 0, rate, height, width, img_h)
    gt_path = path / "gt.jsonl"
    if not gt_path.is_file():
        raise InputError(f"{gt_path}: missing")
    for i, line in enumerate(gt_path.read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
            frame = int(rec["frame"])
            for key in ("actor_id", "class_name", "amodal_box", "visibility", "distance",
                        "posture"):
                rec[key]  # noqa: B018  presence check
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as err:
            raise InputError(f"{gt_path}, line {i}: not a ground-truth record ({err})") \
                from None
        run.gt.setdefault(frame, []).append(rec)
    det = _mot(path / "det.txt", 7)
    trk = _mot(path / "tracks.txt", 6)
    for f in np.unique(det[:, 0]).astype(int):
        rows = det[det[:, 0] == f]
        run.dets[int(f)] = np.c_[rows[:, 2], rows[:, 3], rows[:, 2] + rows[:, 4],
                                 rows[:, 3] + rows[:, 5], rows[:, 6]]
    for f in np.unique(trk[:, 0]).astype(int):
        rows = trk[trk[:, 0] == f]
        run.tracks[int(f)] = (rows[:, 1].astype(int),
                              np.c_[rows[:, 2], rows[:, 3], rows[:, 2] + rows[:, 4],
                                    rows[:, 3] + rows[:, 5]])
    frames = [*run.gt, *run.dets, *run.tracks]
    report = path / "report.json"
    n = 0
    if report.is_file():
        try:
            n = int(json.loads(report.read_text(encoding="utf-8")).get("frames", 0))
        except (json.JSONDecodeError, TypeError, ValueError):
            n = 0
    run.frames = max([n, *frames]) if frames or n else 0
    return run
