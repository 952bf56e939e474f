"""What the real stack did to each object, frame by frame: the input of the version 2 fit
(box biases, miss chain) and of the per-variable validation.

Per frame each ground-truth record is matched to the frame's detections and its tracks
(IoU of the visible box >= ``min_iou``, one to one, as :mod:`paddysim.pem.fit` does).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from paddysim.pem import bins
from paddysim.pem.border import bottom_share
from paddysim.pem.edges import edge_errors
from paddysim.pem.match import assign
from paddysim.pem.runs import Run

MIN_VISIBILITY = 0.5  # box errors only from objects at least half seen
MAX_TRUNCATION = 0.02  # … and (nearly) inside the image, so the reference box is whole


@dataclass
class FrameState:
    frame: int
    record: dict
    range_m: float
    range_bin: int
    detected: bool
    track_id: int | None
    edge_error: tuple[float, float, float, float] | None  # vs the amodal box, when tracked
    # the tracked box's bottom / image height when the amodal box ends below the image
    bottom_share: float | None = None


def box_reference(record: dict) -> list[float] | None:
    """The reference box of edge errors (the amodal box) when the record qualifies for
    box errors (visibility and truncation), else None."""
    if float(record["visibility"]) < MIN_VISIBILITY or \
            float(record.get("truncation", 0.0)) > MAX_TRUNCATION:
        return None
    return record.get("amodal_box")


def _box(rec: dict) -> list[float]:
    return rec["visible_box"] if rec.get("visible_box") is not None else rec["amodal_box"]


def object_states(run: Run, min_iou: float) -> dict[int, list[FrameState]]:
    """actor id → its frames in view (ascending) with what detector and tracker did."""
    out: dict[int, list[FrameState]] = defaultdict(list)
    for f in range(1, run.frames + 1):
        recs = run.gt.get(f, [])
        if not recs:
            continue
        boxes = np.array([_box(r) for r in recs], float).reshape(-1, 4)
        dets = run.dets.get(f, np.zeros((0, 5)))
        ids, tboxes = run.tracks.get(f, (np.zeros(0, int), np.zeros((0, 4))))
        to_det = assign(boxes, dets[:, :4], min_iou)
        to_trk = assign(boxes, tboxes, min_iou)
        for i, rec in enumerate(recs):
            r = run.ground_range(rec)
            j = to_trk.get(i)
            err = None
            ref = box_reference(rec)
            if j is not None and ref is not None:
                err = edge_errors(ref, tboxes[j])
            share = bottom_share(rec.get("amodal_box"), tboxes[j], run.height) \
                if j is not None else None
            out[int(rec["actor_id"])].append(FrameState(
                f, rec, r, bins.range_bin(r), i in to_det,
                int(ids[j]) if j is not None else None, err, share))
    return out


def stretches(frames: list[FrameState]) -> list[list[FrameState]]:
    """``frames`` cut where a frame is missing (the object was out of view in between)."""
    out: list[list[FrameState]] = []
    for s in frames:
        if out and s.frame == out[-1][-1].frame + 1:
            out[-1].append(s)
        else:
            out.append([s])
    return out
