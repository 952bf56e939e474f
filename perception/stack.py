"""The paper's loop for one frame: detect → describe each box → deep SORT (or any tracker).

Used by ``perception track-video`` on real footage and by the simulator's closed loop
(which may pass its own detections, e.g. an oracle's). Keeps per-stage wall times.

The tracker is fed the detections and features **as their det.txt rows read back**
(:func:`perception.mot_io.as_recorded`: boxes to 0.01 px, scores to 1e-4), so a replay of
the recorded file drives it with the very same numbers and writes the same tracks.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from perception.mot_io import as_recorded

Detect = Callable[[np.ndarray], np.ndarray]  # RGB (H, W, 3) uint8 → (N, 6) detections
Describe = Callable[[np.ndarray, np.ndarray], np.ndarray]  # image, boxes (N, 4) → (N, D)


class StackOutput(NamedTuple):
    """One frame's perception.

    Attributes:
        detections: ``(N, 6)`` float32 x1, y1, x2, y2 (px), score, class (0 person,
            1 buffalo), as detected (the tracker got them as recorded, see the module doc).
        features: ``(N, D)`` float32 appearance descriptors, or None (constant / no tracker).
        tracks: the tracker's output (objects with ``track_id``, ``box``, ``centre`` …).
    """

    detections: np.ndarray
    features: np.ndarray | None
    tracks: list


class PerceptionStack:
    """Detector (optional), appearance descriptor (None = constant) and tracker (None =
    detection only; else an object with ``update(boxes (N, 6), features, image, camera)``,
    see :mod:`perception.tracking.registry`). ``timings`` holds seconds per frame for
    detect / encode / track."""

    def __init__(self, detect: Detect | None, describe: Describe | None, tracker) -> None:
        self.detect, self.describe, self.tracker = detect, describe, tracker
        self.timings: dict[str, list[float]] = {"detect": [], "encode": [], "track": []}

    def step(self, rgb: np.ndarray, detections: np.ndarray | None = None, camera=None
             ) -> StackOutput:
        """One frame → :class:`StackOutput` (``detections`` given: the detector is skipped)."""
        t0 = time.perf_counter()
        if detections is None:
            if self.detect is None:
                raise ValueError("no detector and no detections given")
            detections = self.detect(rgb)
        dets = np.asarray(detections, np.float32).reshape(-1, 6)
        t1 = time.perf_counter()
        self.timings["detect"].append(t1 - t0)
        if self.tracker is None:
            return StackOutput(dets, None, [])
        features = self.describe(rgb, dets[:, :4]) if self.describe is not None and len(dets) \
            else None
        if self.describe is not None and features is None:
            features = np.zeros((0, 0), np.float32)
        recorded, features = as_recorded(dets, features)
        if features is not None and features.shape[1] == 0:
            features = None
        t2 = time.perf_counter()
        tracks = self.tracker.update(recorded, features, rgb, camera=camera)
        self.timings["encode"].append(t2 - t1)
        self.timings["track"].append(time.perf_counter() - t2)
        return StackOutput(dets, features, tracks)

    def timing_ms(self) -> dict[str, float]:
        """Median milliseconds per frame of each stage (``detect_ms`` …)."""
        return timing_ms(self.timings)


def timing_ms(timings: dict[str, list[float]]) -> dict[str, float]:
    """``{"NAME_ms": median ms}`` of per-frame second lists (0 where a list is empty)."""
    return {f"{k}_ms": round(1000 * float(np.median(v)), 3) if v else 0.0
            for k, v in timings.items()}
