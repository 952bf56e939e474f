"""Intersection over union between track boxes and detections, vectorised.

The arithmetic (and its float32/float64 mix: detection boxes are float32, Kalman boxes
float64) is the reference's ``iou`` applied to every pair at once.
"""

from __future__ import annotations

import numpy as np

from perception.tracking.linear_assignment import INFTY_COST


def iou_matrix(track_tlwh: np.ndarray, det_tlwh: np.ndarray) -> np.ndarray:
    """``(T, N)`` IoU of every track box with every detection box.

    Args:
        track_tlwh: ``(T, 4)`` float64 top-left x, y, width, height (px).
        det_tlwh: ``(N, 4)`` float32 boxes in the same format.
    """
    b_tl = track_tlwh[:, None, :2]
    b_br = (track_tlwh[:, :2] + track_tlwh[:, 2:])[:, None, :]
    c_tl = det_tlwh[None, :, :2]
    c_br = (det_tlwh[:, :2] + det_tlwh[:, 2:])[None, :, :]
    wh = np.maximum(0.0, np.minimum(b_br, c_br) - np.maximum(b_tl, c_tl))
    inter = wh[:, :, 0] * wh[:, :, 1]
    area_b = (track_tlwh[:, 2] * track_tlwh[:, 3])[:, None]
    area_c = (det_tlwh[:, 2] * det_tlwh[:, 3])[None, :]
    return inter / (area_b + area_c - inter)


def iou_cost(
    track_tlwh: np.ndarray, time_since_update: np.ndarray, det_tlwh: np.ndarray
) -> np.ndarray:
    """``(T, N)`` cost ``1 - IoU``; rows of tracks not updated in the last frame
    (``time_since_update > 1``) get :data:`INFTY_COST`, as in the reference."""
    cost = 1.0 - iou_matrix(track_tlwh, det_tlwh)
    stale = np.asarray(time_since_update) > 1
    if stale.any():
        cost[stale] = INFTY_COST
    return cost
