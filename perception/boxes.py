"""Intersection over union of axis-aligned image boxes: the one IoU of the project.

Every IoU matrix (NMS and box merging, the trackers' association, the metrics, the
perception-error model's matching, the dataset tools) comes from :func:`iou_from_corners`,
so all of them share one rule for degenerate boxes, TrackEval's:

- a box whose area is at most machine epsilon (zero width or height, a negative width or
  height, or a sliver under 2.2e-16 px²) overlaps nothing: its IoU is 0 with every box,
  **itself and an identical box included**;
- a pair whose union is at most machine epsilon scores 0;
- an inverted box (x2 < x1 *and* y2 < y1, so a positive signed area) has no intersection
  with anything, so it scores 0 too.

Nothing is ever NaN or negative: IoU lies in ``[0, 1]``.
"""

from __future__ import annotations

import numpy as np

EPS = float(np.finfo(float).eps)
"""Areas and unions at most this (px²) count as empty."""


def iou_from_corners(a_tl: np.ndarray, a_br: np.ndarray, b_tl: np.ndarray, b_br: np.ndarray,
                     area_a: np.ndarray, area_b: np.ndarray) -> np.ndarray:
    """``(N, M)`` IoU from corners and areas already computed by the caller.

    The arithmetic is done in the inputs' own dtypes (numpy promotion, no cast), so a
    caller that must match a reference implementation to the last bit (deep SORT's
    float32 detections against float64 tracks) keeps its numbers.

    Args:
        a_tl, a_br: ``(N, 2)`` top-left and bottom-right corners ``x, y`` (px).
        b_tl, b_br: ``(M, 2)`` the same for the second set.
        area_a, area_b: ``(N,)`` / ``(M,)`` signed areas (px²).

    Returns:
        ``(N, M)`` IoU in ``[0, 1]``, degenerate pairs 0 (see the module doc).
    """
    iw = np.minimum(a_br[:, None, 0], b_br[None, :, 0]) - np.maximum(a_tl[:, None, 0],
                                                                       b_tl[None, :, 0])
    ih = np.minimum(a_br[:, None, 1], b_br[None, :, 1]) - np.maximum(a_tl[:, None, 1],
                                                                       b_tl[None, :, 1])
    inter = np.maximum(iw, 0.0) * np.maximum(ih, 0.0)
    union = area_a[:, None] + area_b[None, :] - inter
    inter[area_a <= EPS, :] = 0.0
    inter[:, area_b <= EPS] = 0.0
    empty = union <= EPS
    inter[empty] = 0.0
    union[empty] = 1.0
    return inter / union


def iou_xyxy(boxes_a: np.ndarray, boxes_b: np.ndarray) -> np.ndarray:
    """IoU between every box of ``boxes_a`` and every box of ``boxes_b`` (float64).

    Args:
        boxes_a: ``(N, 4)`` boxes ``x1, y1, x2, y2`` in px (anything reshapeable to it).
        boxes_b: ``(M, 4)`` boxes, same layout.

    Returns:
        ``(N, M)`` float64 IoU in ``[0, 1]``; degenerate boxes score 0 (module doc).
    """
    a = np.asarray(boxes_a, dtype=float).reshape(-1, 4)
    b = np.asarray(boxes_b, dtype=float).reshape(-1, 4)
    area_a = (a[:, 2] - a[:, 0]) * (a[:, 3] - a[:, 1])
    area_b = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
    return iou_from_corners(a[:, :2], a[:, 2:], b[:, :2], b[:, 2:], area_a, area_b)


def iou_xywh(boxes_a: np.ndarray, boxes_b: np.ndarray) -> np.ndarray:
    """As :func:`iou_xyxy` for boxes ``x, y, w, h`` (top-left corner, size; px).

    The corners are ``x + w``, ``y + h`` and the areas are taken from the corners, as
    TrackEval does, so the metrics equal TrackEval's to the last bit.
    """
    a = np.asarray(boxes_a, dtype=float).reshape(-1, 4)
    b = np.asarray(boxes_b, dtype=float).reshape(-1, 4)
    return iou_xyxy(np.c_[a[:, :2], a[:, :2] + a[:, 2:]], np.c_[b[:, :2], b[:, :2] + b[:, 2:]])
