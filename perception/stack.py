"""The paper's loop for one frame: detect → describe each box → deep SORT.

Used by ``perception track-video`` on real footage and by the simulator's closed loop
(which may pass its own detections, e.g. an oracle's). Keeps per-stage wall times.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

Detect = Callable[[np.ndarray], np.ndarray]  # RGB (H, W, 3) uint8 → (N, 6) detections
Describe = Callable[[np.ndarray, np.ndarray], np.ndarray]  # image, boxes (N, 4) → (N, D)


class PerceptionStack:
    """Detector (optional), appearance descriptor (None = constant) and tracker (None =
    detection only). ``timings`` holds seconds per frame for detect / encode / track."""

    def __init__(self, detect: Detect | None, describe: Describe | None, tracker) -> None:
        self.detect, self.describe, self.tracker = detect, describe, tracker
        self.timings: dict[str, list[float]] = {"detect": [], "encode": [], "track": []}

    def step(self, rgb: np.ndarray, detections: np.ndarray | None = None, camera=None
             ) -> tuple[np.ndarray, list]:
        """One frame → (detections (N, 6) x1, y1, x2, y2, score, class; tracks)."""
        t0 = time.perf_counter()
        if detections is None:
            if self.detect is None:
                raise ValueError("no detector and no detections given")
            detections = self.detect(rgb)
        dets = np.asarray(detections, np.float32).reshape(-1, 6)
        t1 = time.perf_counter()
        self.timings["detect"].append(t1 - t0)
        if self.tracker is None:
            return dets, []
        features = self.describe(rgb, dets[:, :4]) if self.describe is not None and len(dets) \
            else None
        t2 = time.perf_counter()
        tracks = self.tracker.update(dets[:, :4], dets[:, 4], dets[:, 5].astype(int), features,
                                     camera=camera)
        self.timings["encode"].append(t2 - t1)
        self.timings["track"].append(time.perf_counter() - t2)
        return dets, tracks

    def timing_ms(self) -> dict[str, float]:
        """Median milliseconds per frame of each stage (``detect_ms`` …)."""
        return {f"{k}_ms": round(1000 * float(np.median(v)), 3) if v else 0.0
                for k, v in self.timings.items()}
