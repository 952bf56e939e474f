"""The ``trackers`` package (roboflow) as a peer: its SORT and ByteTrack on our inputs.

A benchmark- and test-only extra (it needs supervision, installed beside the headless
OpenCV with ``--no-deps``)::

    .venv/bin/pip install --no-deps trackers==2.6.1 supervision==0.31.2 pydeprecate
    .venv/bin/pip install requests defusedxml rich

:func:`peer_tracker` builds the peer with the parameters that make it comparable to
ours (:func:`peer_parameters`); :func:`run_peer` and :func:`run_ours` track the same
frames and return rows ``(frame, id, x1, y1, x2, y2)`` with the peer's ids moved to
count from 1 as ours do.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Sequence

import numpy as np

Frame = tuple[np.ndarray, np.ndarray]  # boxes (N, 4) x1, y1, x2, y2 px; scores (N,)
PEER_KINDS = ("sort", "bytetrack")


def peer_status() -> tuple[bool, str]:
    """Whether the peer imports, and a note (its version, or why not and how to fix)."""
    try:
        import supervision  # noqa: F401
        import trackers  # noqa: F401
    except Exception as err:  # noqa: BLE001 - any import failure means "skipped"
        return False, (f"trackers not importable ({type(err).__name__}: {err}); install "
                       "the test-only extra: pip install --no-deps trackers==2.6.1 "
                       "supervision==0.31.2 pydeprecate && pip install requests defusedxml rich")
    return True, f"trackers {importlib.metadata.version('trackers')}"


def peer_parameters(kind: str, config) -> dict:
    """The peer's constructor arguments equal to our ``config`` (a Sort/ByteTrackConfig)."""
    args = dict(lost_track_buffer=config.max_age, frame_rate=30.0,
                track_activation_threshold=config.new_track_confidence,
                minimum_consecutive_frames=config.n_init,
                minimum_iou_threshold=1.0 - config.max_iou_distance)
    if kind == "bytetrack":
        args["high_conf_det_threshold"] = config.high_confidence
    return args


def peer_tracker(kind: str, config):
    """A fresh peer tracker of ``kind`` ('sort' or 'bytetrack') configured as ``config``."""
    from trackers import ByteTrackTracker, SORTTracker

    cls = {"sort": SORTTracker, "bytetrack": ByteTrackTracker}[kind]
    return cls(**peer_parameters(kind, config))


def peer_step(tracker, boxes: np.ndarray, scores: np.ndarray):
    """One peer update; returns its ``sv.Detections`` (``tracker_id`` -1 = no track)."""
    import supervision as sv

    dets = sv.Detections(xyxy=np.asarray(boxes, np.float32).reshape(-1, 4),
                         confidence=np.asarray(scores, np.float32).reshape(-1),
                         class_id=np.zeros(len(scores), dtype=int))
    return tracker.update(dets)


def run_peer(kind: str, config, frames: Sequence[Frame]) -> list[tuple]:
    """Rows ``(frame, id, x1, y1, x2, y2)`` (frames from 1, ids from 1) of the peer."""
    tracker = peer_tracker(kind, config)
    rows = []
    for k, (boxes, scores) in enumerate(frames, start=1):
        out = peer_step(tracker, boxes, scores)
        for box, tid in zip(out.xyxy.tolist(), out.tracker_id.tolist(), strict=True):
            if tid >= 0:
                rows.append((k, tid + 1, *box))
    return sorted(rows)


def run_ours(kind: str, config, frames: Sequence[Frame]) -> list[tuple]:
    """The same rows from our tracker of ``kind`` with ``config`` (float32 boxes, as the
    peer's ``sv.Detections`` hold them)."""
    from perception.tracking.variants.bytetrack import ByteTracker
    from perception.tracking.variants.sort import SortTracker

    tracker = {"sort": SortTracker, "bytetrack": ByteTracker}[kind](config)
    rows = []
    for k, (boxes, scores) in enumerate(frames, start=1):
        b = np.asarray(boxes, np.float32).astype(np.float64).reshape(-1, 4)
        s = np.asarray(scores, np.float32).astype(np.float64).reshape(-1)
        for o in tracker.update(b, s, np.zeros(len(s), dtype=np.int64)):
            rows.append((k, o.track_id, *o.box))
    return sorted(rows)
