"""Image points to the flat ground z = 0 through a pinhole camera.

Conventions: pixel ``(u, v)`` with u right and v down; camera frame as OpenCV (x right,
y down, z forward along the optical axis); intrinsics ``K`` (3, 3) in px; world frame in
metres with the ground at z = 0 (the water surface in paddysim).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CameraModel:
    """A calibrated camera: ``K`` (3, 3) and the (4, 4) rigid pose ``world_from_camera``
    (a point ``p_c`` in camera coordinates is ``world_from_camera @ [p_c, 1]`` in the world).
    Build from the inverse with :meth:`from_camera_from_world`."""

    K: np.ndarray
    world_from_camera: np.ndarray

    def __post_init__(self) -> None:
        k = np.asarray(self.K, dtype=np.float64)
        pose = np.asarray(self.world_from_camera, dtype=np.float64)
        if k.shape != (3, 3):
            raise ValueError(f"K must be 3x3, got {k.shape}")
        if pose.shape != (4, 4):
            raise ValueError(f"world_from_camera must be 4x4, got {pose.shape}")
        object.__setattr__(self, "K", k)
        object.__setattr__(self, "world_from_camera", pose)
        object.__setattr__(self, "_k_inv", np.linalg.inv(k))

    @classmethod
    def from_camera_from_world(cls, K: np.ndarray, camera_from_world: np.ndarray) -> CameraModel:
        """Camera from the world-to-camera (extrinsic) transform instead."""
        return cls(K, np.linalg.inv(np.asarray(camera_from_world, dtype=np.float64)))

    def pixels_to_ground(self, uv: np.ndarray) -> np.ndarray:
        """World ``(x, y)`` in metres where the rays of pixels ``uv`` (N, 2) meet z = 0.

        Returns:
            ``(N, 2)`` float64; rows are NaN where the ray is parallel to the ground or meets
            it behind the camera.
        """
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        rays_c = np.c_[uv, np.ones(len(uv))] @ self._k_inv.T  # (N, 3) camera frame
        rot, origin = self.world_from_camera[:3, :3], self.world_from_camera[:3, 3]
        rays_w = rays_c @ rot.T
        dz = rays_w[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = -origin[2] / dz
        ok = np.isfinite(s) & (s > 0)
        out = np.full((len(uv), 2), np.nan)
        out[ok] = origin[:2] + s[ok, None] * rays_w[ok, :2]
        return out


def ground_positions(camera: CameraModel, boxes_xyxy: np.ndarray) -> np.ndarray:
    """``(N, 2)`` ground ``(x, y)`` in metres of the bottom centres of boxes (N, 4) x1, y1,
    x2, y2 (px); NaN rows where the bottom centre is above the horizon."""
    b = np.asarray(boxes_xyxy, dtype=np.float64).reshape(-1, 4)
    return camera.pixels_to_ground(np.c_[(b[:, 0] + b[:, 2]) / 2, b[:, 3]])
