"""Intersection over union between track boxes and detections, vectorised.

The arithmetic (and its float32/float64 mix: detection boxes are float32, Kalman boxes
float64; areas as width × height) is the reference's ``iou`` applied to every pair at once,
through :func:`perception.boxes.iou_from_corners`; a degenerate pair scores 0 (the
reference divides 0 by 0 there and gets NaN).
"""

from __future__ import annotations

import numpy as np

from perception.boxes import iou_from_corners
from perception.tracking.linear_assignment import INFTY_COST


def iou_matrix(track_tlwh: np.ndarray, det_tlwh: np.ndarray) -> np.ndarray:
    """``(T, N)`` IoU of every track box with every detection box.

    Args:
        track_tlwh: ``(T, 4)`` float64 top-left x, y, width, height (px).
        det_tlwh: ``(N, 4)`` float32 boxes in the same format.
    """
    t_tl, d_tl = track_tlwh[:, :2], det_tlwh[:, :2]
    return iou_from_corners(t_tl, t_tl + track_tlwh[:, 2:], d_tl, d_tl + det_tlwh[:, 2:],
                            track_tlwh[:, 2] * track_tlwh[:, 3], det_tlwh[:, 2] * det_tlwh[:, 3])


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
