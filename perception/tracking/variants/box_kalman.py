"""The corner-form constant-velocity Kalman filter of SORT and ByteTrack, batched.

State per track ``x1, y1, x2, y2, vx1, vy1, vx2, vy2`` (px, px per frame), measurement the
box corners, ``F`` = constant velocity with dt = 1 frame, ``H = [I 0]``, and the noises of
the ``trackers`` package (roboflow, the peer this project checks against): initial
covariance ``I``, ``Q = 0.01 I``, ``R = 0.1 I``. Those are the same for every coordinate
and never depend on the measurements, so a track's 8×8 covariance is one 2×2 block
``[[pp, pv], [pv, vv]]`` repeated on the four coordinates: the filter stores three numbers
per track, ``cov (T, 3)`` = ``pp, pv, vv``. The peer updates the covariance in Joseph form,
this filter in the standard form (the same numbers in exact arithmetic; last-bit
differences only).
"""

from __future__ import annotations

import numpy as np

P0 = (1.0, 0.0, 1.0)
Q = 0.01
R = 0.1


def initiate(boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """New states from ``(N, 4)`` x1, y1, x2, y2 boxes: means ``(N, 8)``, covs ``(N, 3)``."""
    n = len(boxes)
    mean = np.zeros((n, 8))
    mean[:, :4] = boxes
    return mean, np.tile(np.array(P0), (n, 1))


def predict(mean: np.ndarray, cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One frame: ``x += v``; ``P = F P Fᵀ + Q`` (on the 2×2 blocks)."""
    new = mean.copy()
    new[:, :4] += mean[:, 4:]
    pp, pv, vv = cov[:, 0], cov[:, 1], cov[:, 2]
    out = np.empty_like(cov)
    out[:, 0] = pp + 2.0 * pv + vv + Q
    out[:, 1] = pv + vv
    out[:, 2] = vv + Q
    return new, out


def update(
    mean: np.ndarray, cov: np.ndarray, boxes: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Measurement update of ``M`` states with one ``(4,)`` box each (``boxes (M, 4)``)."""
    pp, pv, vv = cov[:, 0:1], cov[:, 1:2], cov[:, 2:3]
    s = pp + R
    kp, kv = pp / s, pv / s
    innovation = boxes - mean[:, :4]
    new = mean.copy()
    new[:, :4] += kp * innovation
    new[:, 4:] += kv * innovation
    out = np.empty_like(cov)
    out[:, 0:1] = pp - kp * pp
    out[:, 1:2] = pv - kp * pv
    out[:, 2:3] = vv - kv * pv
    return new, out

