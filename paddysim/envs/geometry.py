"""The machine's footprint and the field ↔ machine frame conversions the env needs.

Machine frame: origin on the water under the rear axle, x ahead, y left (as in
:mod:`paddysim.world.transplanter`). The footprint is the box around the transplanter's
parts: the planting float at the back, the camera crossbar at the front.
"""

from __future__ import annotations

import numpy as np

FRONT = 1.8  # m ahead of the rear axle: the camera on its crossbar
REAR = -1.3  # m: the back of the planting float
HALF_WIDTH = 0.75  # m: the planting unit's half width


def to_machine(xy, machine_xy: np.ndarray, yaw: float) -> np.ndarray:
    """Field points (N, 2) → machine frame (N, 2)."""
    c, s = np.cos(yaw), np.sin(yaw)
    d = np.asarray(xy, float).reshape(-1, 2) - machine_xy
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)


def rotate_to_machine(v, yaw: float) -> np.ndarray:
    """Field vectors (N, 2) → machine-frame components (N, 2)."""
    c, s = np.cos(yaw), np.sin(yaw)
    v = np.asarray(v, float).reshape(-1, 2)
    return np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1]], axis=1)


def to_field(ahead_left, machine_xy: np.ndarray, yaw: float) -> np.ndarray:
    """A machine-frame point (2,) → field (2,)."""
    c, s = np.cos(yaw), np.sin(yaw)
    a, b = float(ahead_left[0]), float(ahead_left[1])
    return np.asarray(machine_xy, float) + np.array([c * a - s * b, s * a + c * b])


def camera_pose(cam_cfg, machine_xy: np.ndarray, yaw: float,
                mount: np.ndarray | None = None) -> np.ndarray:
    """world_from_camera (4, 4) for a :class:`paddysim.sensors.camera.CameraConfig` on the machine
    (the same geometry as ``Camera.pose``, without a renderer); ``mount`` caches
    ``cam_cfg.mount_rotation()``."""
    c, s = np.cos(yaw), np.sin(yaw)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    pose = np.eye(4)
    pose[:3, :3] = rz @ (cam_cfg.mount_rotation() if mount is None else mount)
    f = cam_cfg.mount_forward
    pose[:3, 3] = [machine_xy[0] + c * f, machine_xy[1] + s * f, cam_cfg.mount_height]
    return pose
