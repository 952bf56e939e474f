"""One sequence ready for the tracking metrics: per frame, GT and tracker ids, boxes and IoU.

The container mirrors the ``data`` dict that TrackEval's metric classes read
(``gt_ids``, ``tracker_ids``, ``similarity_scores``, ``num_*``), built from flat MOTChallenge
rows. Ids are relabelled to ``0..K-1`` in sorted order of the original ids, as TrackEval does,
so that assignment problems see the same matrices in the same order.

"Don't care" ground truth (too occluded, too small, inactive) is handled as in TrackEval's
MOTChallenge preprocessing of distractor classes: in each frame, tracker boxes are matched to
*all* ground truth by Hungarian assignment on IoU (pairs below 0.5 not allowed); a tracker box
matched to a don't-care box is removed, then the don't-care boxes are removed. Such a box is
thus neither a hit nor a miss, and the box that covers it is no false positive.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from perception.boxes import iou_xywh
from perception.errors import InputError

_EPS = np.finfo(float).eps


def frame_index(frames: np.ndarray, num_frames: int) -> list[np.ndarray]:
    """Row indices of each frame.

    Args:
        frames: ``(N,)`` int frame numbers, counting from 1.
        num_frames: number of frames ``F``; frames above it are ignored.

    Returns:
        ``F`` int arrays; entry ``t`` holds the rows of frame ``t + 1`` in input order.
    """
    frames = np.asarray(frames, dtype=np.int64).reshape(-1)
    order = np.argsort(frames, kind="stable")
    bounds = np.searchsorted(frames[order], np.arange(1, num_frames + 2))
    return [order[bounds[t] : bounds[t + 1]] for t in range(num_frames)]


def frame_pairs(a_frames: np.ndarray, b_frames: np.ndarray
                ) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Row indices ``(a_rows, b_rows)`` of every frame where both sides have rows, in frame
    order (frames count from 1; see :func:`frame_index`)."""
    a_frames = np.asarray(a_frames, dtype=np.int64).reshape(-1)
    b_frames = np.asarray(b_frames, dtype=np.int64).reshape(-1)
    num_frames = int(max(a_frames.max(initial=0), b_frames.max(initial=0)))
    for a, b in zip(frame_index(a_frames, num_frames), frame_index(b_frames, num_frames),
                    strict=True):
        if len(a) and len(b):
            yield a, b


def dont_care_keep(
    gt_frames: np.ndarray,
    gt_boxes: np.ndarray,
    gt_care: np.ndarray,
    hyp_frames: np.ndarray,
    hyp_boxes: np.ndarray,
    threshold: float = 0.5,
) -> np.ndarray:
    """Which hypothesis rows survive the removal of boxes that cover don't-care GT.

    Args:
        gt_frames: ``(G,)`` int frame of each GT row (from 1).
        gt_boxes: ``(G, 4)`` float GT boxes ``x, y, w, h`` in px.
        gt_care: ``(G,)`` bool, False for a don't-care GT row.
        hyp_frames: ``(H,)`` int frame of each hypothesis (track or detection) row.
        hyp_boxes: ``(H, 4)`` float hypothesis boxes in px.
        threshold: minimum IoU for a match (TrackEval: 0.5).

    Returns:
        ``(H,)`` bool, False for a hypothesis matched one-to-one to a don't-care GT box.
    """
    gt_care = np.asarray(gt_care, dtype=bool).reshape(-1)
    keep = np.ones(len(hyp_frames), dtype=bool)
    if gt_care.all() or len(hyp_frames) == 0:
        return keep
    gt_frames = np.asarray(gt_frames, dtype=np.int64)
    hyp_frames = np.asarray(hyp_frames, dtype=np.int64)
    num_frames = int(max(gt_frames.max(initial=0), hyp_frames.max(initial=0)))
    gt_rows, hyp_rows = frame_index(gt_frames, num_frames), frame_index(hyp_frames, num_frames)
    for t in np.unique(gt_frames[~gt_care]) - 1:
        g, h = gt_rows[t], hyp_rows[t]
        if len(h) == 0:
            continue
        scores = iou_xywh(gt_boxes[g], hyp_boxes[h])
        scores[scores < threshold - _EPS] = 0.0
        rows, cols = linear_sum_assignment(-scores)
        ok = scores[rows, cols] > _EPS
        rows, cols = rows[ok], cols[ok]
        keep[h[cols[~gt_care[g[rows]]]]] = False
    return keep


@dataclass(frozen=True)
class Sequence:
    """Per-frame ids, boxes and IoU of one sequence (``F`` frames), TrackEval's layout.

    Attributes:
        gt_ids: ``F`` int arrays ``(G_t,)``, GT ids relabelled ``0..num_gt_ids-1``.
        gt_boxes: ``F`` float arrays ``(G_t, 4)``, ``x, y, w, h`` in px.
        tracker_ids: ``F`` int arrays ``(T_t,)``, tracker ids relabelled ``0..num_tracker_ids-1``.
        tracker_boxes: ``F`` float arrays ``(T_t, 4)`` in px.
        similarity: ``F`` float arrays ``(G_t, T_t)``, IoU of GT rows against tracker rows.
        gt_id_values: ``(num_gt_ids,)`` original GT id of each relabelled id.
        tracker_id_values: ``(num_tracker_ids,)`` original tracker id of each relabelled id.
    """

    gt_ids: list[np.ndarray]
    gt_boxes: list[np.ndarray]
    tracker_ids: list[np.ndarray]
    tracker_boxes: list[np.ndarray]
    similarity: list[np.ndarray]
    gt_id_values: np.ndarray
    tracker_id_values: np.ndarray

    @property
    def num_frames(self) -> int:
        return len(self.gt_ids)

    @property
    def num_gt_ids(self) -> int:
        return len(self.gt_id_values)

    @property
    def num_tracker_ids(self) -> int:
        return len(self.tracker_id_values)

    @property
    def num_gt_dets(self) -> int:
        return int(sum(len(ids) for ids in self.gt_ids))

    @property
    def num_tracker_dets(self) -> int:
        return int(sum(len(ids) for ids in self.tracker_ids))

    def to_trackeval(self) -> dict:
        """The ``data`` dict TrackEval's ``HOTA/CLEAR/Identity.eval_sequence`` expect."""
        return {
            "num_timesteps": self.num_frames,
            "num_gt_ids": self.num_gt_ids,
            "num_tracker_ids": self.num_tracker_ids,
            "num_gt_dets": self.num_gt_dets,
            "num_tracker_dets": self.num_tracker_dets,
            "gt_ids": self.gt_ids,
            "tracker_ids": self.tracker_ids,
            "similarity_scores": self.similarity,
        }


def _relabel(ids: np.ndarray, rows: list[np.ndarray], what: str) -> tuple[list, np.ndarray]:
    values, dense = np.unique(ids, return_inverse=True)
    per_frame = [dense[r] for r in rows]
    for t, frame_ids in enumerate(per_frame):
        if len(np.unique(frame_ids)) != len(frame_ids):
            dup = values[frame_ids[np.argmax(np.bincount(frame_ids))]]
            raise InputError(f"{what} id {dup} appears twice in frame {t + 1}")
    return per_frame, values


def build_sequence(
    gt_frames: np.ndarray,
    gt_ids: np.ndarray,
    gt_boxes: np.ndarray,
    tracker_frames: np.ndarray,
    tracker_ids: np.ndarray,
    tracker_boxes: np.ndarray,
    num_frames: int | None = None,
) -> Sequence:
    """Group flat rows into a :class:`Sequence` (no filtering; see :func:`dont_care_keep`).

    Args:
        gt_frames, tracker_frames: ``(G,)`` / ``(T,)`` int frame numbers from 1.
        gt_ids, tracker_ids: ``(G,)`` / ``(T,)`` int object ids (unique within a frame).
        gt_boxes, tracker_boxes: ``(G, 4)`` / ``(T, 4)`` float ``x, y, w, h`` in px.
        num_frames: sequence length ``F``; default the last frame seen in either input.

    Raises:
        InputError: an id occurs twice in one frame.
    """
    gt_frames = np.asarray(gt_frames, dtype=np.int64).reshape(-1)
    tracker_frames = np.asarray(tracker_frames, dtype=np.int64).reshape(-1)
    gt_boxes = np.asarray(gt_boxes, dtype=float).reshape(-1, 4)
    tracker_boxes = np.asarray(tracker_boxes, dtype=float).reshape(-1, 4)
    if num_frames is None:
        num_frames = int(max(gt_frames.max(initial=0), tracker_frames.max(initial=0)))
    gt_rows = frame_index(gt_frames, num_frames)
    tr_rows = frame_index(tracker_frames, num_frames)
    gt_per_frame, gt_values = _relabel(np.asarray(gt_ids, dtype=np.int64), gt_rows, "ground-truth")
    tr_per_frame, tr_values = _relabel(np.asarray(tracker_ids, dtype=np.int64), tr_rows, "tracker")
    gt_b = [gt_boxes[r] for r in gt_rows]
    tr_b = [tracker_boxes[r] for r in tr_rows]
    sims = [iou_xywh(g, h) for g, h in zip(gt_b, tr_b, strict=True)]
    return Sequence(gt_per_frame, gt_b, tr_per_frame, tr_b, sims, gt_values, tr_values)
