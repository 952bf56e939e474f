"""Intersection over union of axis-aligned image boxes, TrackEval's edge cases included."""

from __future__ import annotations

import numpy as np

_EPS = np.finfo(float).eps


def box_iou_xywh(boxes_a: np.ndarray, boxes_b: np.ndarray) -> np.ndarray:
    """IoU between every box of ``boxes_a`` and every box of ``boxes_b``.

    Args:
        boxes_a: ``(N, 4)`` float boxes ``x, y, w, h`` in pixels (top-left corner, size).
        boxes_b: ``(M, 4)`` float boxes, same layout.

    Returns:
        ``(N, M)`` float IoU in ``[0, 1]``. As in TrackEval, a pair involving a box of zero
        (or negative) area, or with zero union, scores 0.
    """
    a = np.asarray(boxes_a, dtype=float).reshape(-1, 4)
    b = np.asarray(boxes_b, dtype=float).reshape(-1, 4)
    ax1, ay1 = a[:, 0], a[:, 1]
    ax2, ay2 = ax1 + a[:, 2], ay1 + a[:, 3]
    bx1, by1 = b[:, 0], b[:, 1]
    bx2, by2 = bx1 + b[:, 2], by1 + b[:, 3]
    iw = np.minimum(ax2[:, None], bx2[None, :]) - np.maximum(ax1[:, None], bx1[None, :])
    ih = np.minimum(ay2[:, None], by2[None, :]) - np.maximum(ay1[:, None], by1[None, :])
    inter = np.maximum(iw, 0.0) * np.maximum(ih, 0.0)
    area_a = (ax2 - ax1) * (ay2 - ay1)
    area_b = (bx2 - bx1) * (by2 - by1)
    union = area_a[:, None] + area_b[None, :] - inter
    inter[area_a <= _EPS, :] = 0.0
    inter[:, area_b <= _EPS] = 0.0
    bad_union = union <= _EPS
    inter[bad_union] = 0.0
    union[bad_union] = 1.0
    return inter / union
