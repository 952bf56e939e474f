"""The reference application's detection pre-processing (deep_sort_app.py).

Order, as there: drop boxes lower than ``min_detection_height``, drop scores below
``min_confidence``, then run its non-maximum suppression — which also puts the survivors in
descending score order even when ``nms_max_overlap`` is 1.0 (no suppression). That order is
the order in which new tracks take IDs, so it is kept.
"""

from __future__ import annotations

import numpy as np


def non_max_suppression(
    tlwh: np.ndarray, max_bbox_overlap: float, scores: np.ndarray | None = None
) -> np.ndarray:
    """Indices of the boxes that survive the reference's greedy NMS, in pick order.

    Overlap is the intersection over the *other* box's area with the ``+1`` pixel convention
    of the reference (float32 arithmetic); a box is suppressed when its overlap with a
    higher-scoring pick exceeds ``max_bbox_overlap``.

    Args:
        tlwh: ``(N, 4)`` top-left x, y, width, height (px).
        max_bbox_overlap: suppression threshold; 1.0 suppresses nothing.
        scores: ``(N,)`` scores; ``None`` orders by the boxes' bottom edge, as the reference.

    Returns:
        ``(K,)`` int64 indices into the input.
    """
    boxes = np.asarray(tlwh, dtype=np.float32).reshape(-1, 4)
    if len(boxes) == 0:
        return np.zeros(0, dtype=np.int64)
    if max_bbox_overlap >= 1.0 and scores is not None and boxes[:, 2:].min() >= 0:
        # With w, h >= 0 every overlap (intersection over the other box's area, rounding
        # monotonically) is at most 1: nothing is suppressed, picks come by falling score.
        return np.argsort(scores)[::-1]
    x1, y1 = boxes[:, 0], boxes[:, 1]
    x2 = boxes[:, 2] + boxes[:, 0]
    y2 = boxes[:, 3] + boxes[:, 1]
    area = (x2 - x1 + 1) * (y2 - y1 + 1)
    order = np.argsort(scores) if scores is not None else np.argsort(y2)
    pick = []
    idxs = order
    while len(idxs) > 0:
        last = len(idxs) - 1
        i = idxs[last]
        pick.append(i)
        rest = idxs[:last]
        w = np.maximum(0, np.minimum(x2[i], x2[rest]) - np.maximum(x1[i], x1[rest]) + 1)
        h = np.maximum(0, np.minimum(y2[i], y2[rest]) - np.maximum(y1[i], y1[rest]) + 1)
        overlap = (w * h) / area[rest]
        idxs = rest[~(overlap > max_bbox_overlap)]
    return np.asarray(pick, dtype=np.int64)


def preprocess(
    tlwh: np.ndarray,
    scores: np.ndarray,
    min_confidence: float = 0.8,
    nms_max_overlap: float = 1.0,
    min_detection_height: float = 0.0,
) -> np.ndarray:
    """Indices of the detections the reference application passes to its tracker.

    Args:
        tlwh: ``(N, 4)`` top-left x, y, width, height (px).
        scores: ``(N,)`` detector confidences.
        min_confidence: keep ``score >= min_confidence``.
        nms_max_overlap: NMS threshold (1.0 = no suppression; order by score still applies).
        min_detection_height: keep ``height >= min_detection_height`` (px).

    Returns:
        ``(K,)`` int64 indices into the inputs, in the order the tracker must see them.
    """
    tlwh = np.asarray(tlwh, dtype=np.float64).reshape(-1, 4)
    scores = np.asarray(scores, dtype=np.float64).reshape(len(tlwh))
    return select_detections(tlwh, scores, min_confidence, nms_max_overlap, min_detection_height)


def select_detections(
    tlwh: np.ndarray,
    scores: np.ndarray,
    min_confidence: float,
    nms_max_overlap: float,
    min_detection_height: float,
) -> np.ndarray:
    """:func:`preprocess` for already validated float64 ``(N, 4)`` and ``(N,)`` arrays."""
    if len(tlwh) == 0:
        return np.zeros(0, dtype=np.int64)
    minimum = np.minimum.reduce
    if minimum(scores) >= min_confidence:
        wh_ok = minimum(tlwh[:, 2:], axis=None) >= 0  # every w, h >= 0 (False for NaN)
        if (wh_ok and min_detection_height <= 0) or not (
            minimum(tlwh[:, 3]) < min_detection_height
        ):
            # Nothing filtered. With nms_max_overlap >= 1 and w, h >= 0 every overlap
            # (intersection over the other box's area, rounding monotonically) is at most
            # 1: nothing is suppressed either, picks come by falling score. (float64 >= 0
            # implies float32 >= 0, so the test on the float64 boxes is safe.)
            if nms_max_overlap >= 1.0 and wh_ok:
                return scores.argsort()[::-1]
            return non_max_suppression(tlwh, nms_max_overlap, scores)
    keep = np.flatnonzero(~(tlwh[:, 3] < min_detection_height) & (scores >= min_confidence))
    if len(keep) == 0:
        return keep
    return keep[non_max_suppression(tlwh[keep], nms_max_overlap, scores[keep])]
