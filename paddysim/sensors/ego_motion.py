"""The image transform of the machine's own motion between two camera frames.

A tracker on a moving machine sees every target shift when the machine turns (a
headland) or pitches and rolls (rough ground). The camera's pose is known on the
machine (GPS heading, odometry, IMU; in simulation, exactly), so the shift is too: for a
rotation ``R`` of the camera between frames the pixels move by the infinite homography
``H = K R_curᵀ R_prev K⁻¹``, exact for every point whatever its depth. The translation is
left out: at 0.5–1 m/s and 10 Hz the camera moves 5–10 cm a frame, and targets 5–30 m
away move by a pixel or two, which the Kalman filter's constant velocity absorbs.

``perception`` gets the transform through ``tracker.apply_ego_motion(H)`` (it never
imports ``paddysim``); ``perception track --ego-motion FILE`` reads the same matrices
from a file (:func:`write_transforms`).
"""

from __future__ import annotations

import numpy as np

from paddysim.sensors.camera import Frame


def image_transform(K: np.ndarray, world_from_camera_prev: np.ndarray,
                    world_from_camera_cur: np.ndarray) -> np.ndarray:
    """``(3, 3)`` map of pixels of the previous frame to the current one (rotation part).

    Args:
        K: ``(3, 3)`` intrinsics (px).
        world_from_camera_prev, world_from_camera_cur: ``(4, 4)`` camera poses (OpenCV
            axes: x right, y down, z forward), previous and current frame.
    """
    r_rel = world_from_camera_cur[:3, :3].T @ world_from_camera_prev[:3, :3]
    h = K @ r_rel @ np.linalg.inv(K)
    return h / h[2, 2]


class EgoMotion:
    """Per-frame transforms from a stream of frames: identity for the first."""

    def __init__(self) -> None:
        self._prev: np.ndarray | None = None

    def __call__(self, frame: Frame) -> np.ndarray:
        pose = frame.world_from_camera
        h = np.eye(3) if self._prev is None else image_transform(frame.K, self._prev, pose)
        self._prev = pose
        return h


def write_transforms(path, transforms: list[np.ndarray]) -> None:
    """Write ``frame, h11 … h33`` rows (frames from 1), as ``perception track`` reads."""
    from paddysim.util.fileio import write_text_atomic

    lines = [",".join([str(k)] + [repr(float(v)) for v in np.ravel(h)])
             for k, h in enumerate(transforms, start=1)]
    write_text_atomic(path, "\n".join(lines) + "\n")
