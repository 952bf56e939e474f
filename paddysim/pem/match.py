"""One frame's box matching: a one-to-one, maximum-IoU assignment of GT to boxes."""

from __future__ import annotations

import numpy as np

from perception.boxes import iou_xyxy
from perception.metrics.matching import match_map


def assign(a: np.ndarray, b: np.ndarray, min_iou: float) -> dict[int, int]:
    """Row of ``a`` → row of ``b`` for the pairs of a maximum-IoU (Hungarian) assignment
    made on every pair, kept where the IoU is ``min_iou`` or more.

    ``a (N, 4)``, ``b (M, 4)``: boxes x1, y1, x2, y2 in px.
    """
    if len(a) == 0 or len(b) == 0:
        return {}
    return match_map(iou_xyxy(a, b), min_iou, method="hungarian", gate="after")
