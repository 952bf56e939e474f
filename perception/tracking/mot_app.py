"""deep SORT over a MOTChallenge detection file, as the reference's deep_sort_app.py (with
the settings schema's tracker defaults; ``TrackerConfig.reference()`` for the app's own)."""

from __future__ import annotations

import os

import numpy as np

from perception.fileio import write_text_atomic as atomic_write_text
from perception.mot_io import format_hypotheses, read_detections
from perception.tracking.config import TrackerConfig
from perception.tracking.tracker import Tracker


def track_detections(
    detections: np.ndarray,
    config: TrackerConfig | None = None,
    tracker=None,
    transforms: dict[int, np.ndarray] | None = None,
) -> list[tuple[int, int, float, float, float, float]]:
    """Run the tracker over every frame from the first to the last of ``detections``.

    Args:
        detections: ``(rows, 10 + D)`` ``frame, id, x, y, w, h, conf, x, y, z, features…``
            sorted by frame; ``D = 0`` uses a constant descriptor.
        config: tracker parameters (default: the settings schema's, as the closed loop;
            ``TrackerConfig.reference()`` for deep_sort_app.py's).
        tracker: a tracker of ``perception.tracking.registry`` instead (``config`` unused).
        transforms: ``{frame: (3, 3)}`` ego-motion transforms from the frame before
            (``perception.tracking.ego_motion``), applied before each frame's update.

    Returns:
        ``(frame, id, x, y, w, h)`` per output track and frame, in output order.
    """
    tracker = tracker if tracker is not None else Tracker(config)
    if len(detections) == 0:
        return []
    frames = detections[:, 0].astype(np.int64)
    feats = detections[:, 10:] if detections.shape[1] > 10 else None
    first, last = int(frames[0]), int(frames[-1])
    bounds = np.searchsorted(frames, np.arange(first, last + 2))
    results = []
    for k, frame in enumerate(range(first, last + 1)):
        a, b = int(bounds[k]), int(bounds[k + 1])
        rows = detections[a:b]
        if transforms and frame in transforms:
            tracker.apply_ego_motion(transforms[frame])
        out = tracker.update_tlwh(
            rows[:, 2:6],
            rows[:, 6],
            np.zeros(b - a, dtype=np.int64),
            feats[a:b] if feats is not None else None,
        )
        results += [(frame, o.track_id, *o.tlwh) for o in out]
    return results


def track_file(
    det_path: str | os.PathLike,
    out_path: str | os.PathLike,
    config: TrackerConfig | None = None,
    tracker=None,
    transforms: dict[int, np.ndarray] | None = None,
) -> int:
    """Track a detection file and write the hypotheses atomically; returns the row count."""
    results = track_detections(read_detections(det_path), config, tracker, transforms)
    atomic_write_text(out_path, format_hypotheses(results))
    return len(results)
