"""Ego-motion compensation: carry Kalman states from the last frame's image into this one.

On a machine the camera's pose change between two frames is known (GPS heading,
odometry, an IMU); the caller turns it into a 3×3 image transform ``H`` that maps pixel
``(u, v, 1)`` of frame ``k - 1`` to frame ``k`` (``paddysim.sensors.ego_motion`` does it from the
simulated camera pose). Before the Kalman prediction of frame ``k`` the tracker moves each
track's state through ``H``: the box centre is mapped, its size is scaled by how ``H``
stretches the box's vertical centre line, and its velocity is the difference of the mapped
``centre + velocity`` and the mapped centre. The covariance is left as it is (for the
frame-to-frame rotations of a machine ``H`` is close to a translation; BoT-SORT's affine
compensation rotates it, a departure without measurable effect at these angles).

Files (``perception track --ego-motion FILE``): comma or whitespace text, one row per
frame ``frame, h11, h12, h13, h21, h22, h23, h31, h32, h33`` (frames counted as in the
detection file); frames without a row use the identity.
"""

from __future__ import annotations

import os

import numpy as np

from perception.errors import InputError

__all__ = ["read_transforms", "warp_points", "warp_xyah_states", "warp_xyxy_states"]


def warp_points(transform: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``(N, 2)`` pixels mapped through the ``(3, 3)`` transform (homogeneous division)."""
    pts = np.asarray(points, dtype=np.float64)
    h = np.asarray(transform, dtype=np.float64)
    w = pts @ h[:2, :2].T + h[:2, 2]
    z = pts @ h[2, :2] + h[2, 2]
    return w / z[:, None]


def _warp_centre_height(
    transform: np.ndarray, cx: np.ndarray, cy: np.ndarray, height: np.ndarray,
    vx: np.ndarray, vy: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mapped centres, height scale factors and velocities of ``T`` boxes (all ``(T,)``)."""
    t = len(cx)
    pts = np.empty((4 * t, 2))
    half = height / 2
    pts[:t, 0], pts[:t, 1] = cx, cy
    pts[t:2 * t, 0], pts[t:2 * t, 1] = cx + vx, cy + vy
    pts[2 * t:3 * t, 0], pts[2 * t:3 * t, 1] = cx, cy - half
    pts[3 * t:, 0], pts[3 * t:, 1] = cx, cy + half
    out = warp_points(transform, pts)
    centre, moved, top, bottom = out[:t], out[t:2 * t], out[2 * t:3 * t], out[3 * t:]
    new_h = np.hypot(*(bottom - top).T)
    scale = np.divide(new_h, height, out=np.ones_like(new_h), where=height > 0)
    return centre, scale, moved[:, 0] - centre[:, 0], moved[:, 1] - centre[:, 1]


def warp_xyah_states(mean: np.ndarray, transform: np.ndarray) -> np.ndarray:
    """deep SORT states ``(T, 8)`` ``x, y, a, h, vx, vy, va, vh`` (centre px, aspect, px,
    per frame) moved through ``transform``; the aspect ratio and its rate are kept."""
    out = np.array(mean, dtype=np.float64, copy=True)
    if len(out) == 0:
        return out
    centre, scale, vx, vy = _warp_centre_height(
        transform, out[:, 0], out[:, 1], out[:, 3], out[:, 4], out[:, 5]
    )
    out[:, 0:2] = centre
    out[:, 3] *= scale
    out[:, 4], out[:, 5] = vx, vy
    out[:, 7] *= scale
    return out


def warp_xyxy_states(mean: np.ndarray, transform: np.ndarray) -> np.ndarray:
    """SORT / ByteTrack states ``(T, 8)`` ``x1, y1, x2, y2`` and their velocities (px,
    px per frame) moved through ``transform`` (centre mapped, size scaled)."""
    out = np.array(mean, dtype=np.float64, copy=True)
    if len(out) == 0:
        return out
    cx, cy = (out[:, 0] + out[:, 2]) / 2, (out[:, 1] + out[:, 3]) / 2
    w, h = out[:, 2] - out[:, 0], out[:, 3] - out[:, 1]
    vcx, vcy = (out[:, 4] + out[:, 6]) / 2, (out[:, 5] + out[:, 7]) / 2
    dvx, dvy = (out[:, 6] - out[:, 4]) / 2, (out[:, 7] - out[:, 5]) / 2  # size rates / 2
    centre, scale, vx, vy = _warp_centre_height(transform, cx, cy, h, vcx, vcy)
    hw, hh = w * scale / 2, h * scale / 2
    out[:, 0], out[:, 2] = centre[:, 0] - hw, centre[:, 0] + hw
    out[:, 1], out[:, 3] = centre[:, 1] - hh, centre[:, 1] + hh
    dvx, dvy = dvx * scale, dvy * scale
    out[:, 4], out[:, 6] = vx - dvx, vx + dvx
    out[:, 5], out[:, 7] = vy - dvy, vy + dvy
    return out


def check_transform(transform: np.ndarray, where: str = "ego-motion transform") -> np.ndarray:
    """``transform`` as a finite ``(3, 3)`` float64 array with ``h33 != 0``, or ValueError."""
    h = np.asarray(transform, dtype=np.float64)
    if h.shape != (3, 3) or not np.isfinite(h).all() or h[2, 2] == 0:
        raise ValueError(f"{where}: expected a finite 3x3 matrix with h33 != 0, got {h!r}")
    return h


def read_transforms(path: str | os.PathLike) -> dict[int, np.ndarray]:
    """Per-frame transforms from a file (see the module docstring): ``{frame: (3, 3)}``.

    Raises:
        InputError: a missing file, a row without 10 numbers, or a bad matrix (names the
            file and line).
    """
    try:
        text = open(path, encoding="utf-8").read()  # noqa: SIM115 - read at once
    except OSError as err:
        raise InputError(f"--ego-motion {path}: cannot read it ({err.strerror}).") from None
    out: dict[int, np.ndarray] = {}
    for n, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.replace(",", " ").split()
        try:
            values = [float(v) for v in parts]
        except ValueError:
            values = []
        if len(values) != 10 or values[0] != int(values[0]):
            raise InputError(
                f"{path}, line {n}: expected 'frame,h11,h12,h13,h21,h22,h23,h31,h32,h33' "
                f"(an integer frame and 9 numbers), got {line!r}."
            )
        try:
            out[int(values[0])] = check_transform(np.reshape(values[1:], (3, 3)))
        except ValueError as err:
            raise InputError(f"{path}, line {n}: {err}.") from None
    return out
