"""A tracker plug-in: ``make_tracker(config) -> object with update(boxes, features, image)``.

``update`` gets one frame's detections ``boxes`` ``(N, 6)`` (x1, y1, x2, y2, score,
class_id; pixels), their appearance ``features`` ``(N, D)`` (or None) and the RGB image
(None when paddysim replays recorded detections), and returns the frame's tracks: here a
list of dicts with ``track_id``, ``box`` (x1, y1, x2, y2) and ``class_id``.
"""

from __future__ import annotations

import numpy as np

from perception.settings import Setting


def iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(A, 4)`` × ``(B, 4)`` xyxy boxes → ``(A, B)`` intersection over union."""
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.prod(np.clip(rb - lt, 0, None), axis=2)
    area = lambda x: np.prod(x[:, 2:] - x[:, :2], axis=1)  # noqa: E731
    return inter / np.maximum(area(a)[:, None] + area(b)[None, :] - inter, 1e-9)


class GreedyIouTracker:
    """Each track takes the unclaimed detection it overlaps most (IoU ≥ ``min_iou``),
    highest IoU first; unmatched detections start tracks; a track unseen for more than
    ``max_age`` frames ends. Output: the tracks updated this frame."""

    def __init__(self, max_age: int, min_iou: float) -> None:
        self.max_age, self.min_iou = int(max_age), float(min_iou)
        self.tracks: list[dict] = []  # {"track_id", "box", "class_id", "missed"}
        self.next_id = 1

    def update(self, boxes: np.ndarray, features, image) -> list[dict]:
        boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 6)
        claimed: set[int] = set()
        if self.tracks and len(boxes):
            overlap = iou(np.array([t["box"] for t in self.tracks]), boxes[:, :4])
            for flat in np.argsort(-overlap, axis=None):
                ti, di = divmod(int(flat), len(boxes))
                if overlap[ti, di] < self.min_iou:
                    break
                track = self.tracks[ti]
                if di in claimed or track["missed"] == 0:  # missed 0: matched this frame
                    continue
                track.update(box=boxes[di, :4].copy(), class_id=int(boxes[di, 5]), missed=0)
                claimed.add(di)
        for di in range(len(boxes)):
            if di not in claimed:
                self.tracks.append({"track_id": self.next_id, "box": boxes[di, :4].copy(),
                                    "class_id": int(boxes[di, 5]), "missed": 0})
                self.next_id += 1
        out = [dict(t) for t in self.tracks if t["missed"] == 0]
        for t in self.tracks:
            t["missed"] += 1  # reset to 0 by the next frame's match
        self.tracks = [t for t in self.tracks if t["missed"] <= self.max_age]
        return out


def make_tracker(config: dict) -> GreedyIouTracker:
    """The factory (``python:paddy_plugins.tracker:make_tracker``); ``config`` is the
    ``tracker.*`` settings."""
    options = config.get("options") or {}
    return GreedyIouTracker(config.get("max_age", 30), options["min_iou"])


# the schema of ``--set tracker.options.KEY=…`` (on the factory: one module may hold
# several factories), checked right after the import
make_tracker.OPTIONS = {  # type: ignore[attr-defined]
    "min_iou": Setting("float", 0.3, "IoU a match needs", minimum=0.0, maximum=1.0,
                       exclusive_minimum=True)}
