"""The camera's view frustum, for culling bodies before a render.

On this renderer (Mesa llvmpipe) every triangle sent to a draw call costs vertex work even
when it falls outside the image, and a body drawn costs in both passes of a frame (colour
and segmentation). Bodies whose bounding sphere lies wholly outside the frustum are parked
out of the way instead, which changes no pixel.
"""

from __future__ import annotations

import numpy as np


class Frustum:
    """A pinhole camera's frustum in the world.

    ``K`` (3, 3) intrinsics, image ``width`` x ``height`` px, ``world_from_camera`` (4, 4)
    with OpenCV axes (x right, y down, z forward), clip distances ``near``/``far`` (m).
    """

    def __init__(self, K: np.ndarray, width: int, height: int, world_from_camera: np.ndarray,
                 near: float, far: float) -> None:
        fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
        # inward unit normals (camera frame) of the four side planes, all through the origin
        sides = [(fx, 0.0, cx), (-fx, 0.0, width - cx), (0.0, fy, cy), (0.0, -fy, height - cy)]
        normals = np.array(sides, float)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        self._normals = normals  # (4, 3): n . p >= 0 inside
        self._rot = world_from_camera[:3, :3].copy()
        self._origin = world_from_camera[:3, 3].copy()
        self.near, self.far = near, far

    def spheres_visible(self, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """Whether each sphere (centres (N, 3) m in the world, radii (N,) m) may be seen:
        (N,) bool, False only where the sphere lies wholly outside the frustum."""
        cam = (np.asarray(centres, float) - self._origin) @ self._rot
        dist = cam @ self._normals.T  # (N, 4) signed distances to the side planes
        r = np.asarray(radii, float)
        inside = (dist >= -r[:, None]).all(axis=1)
        z = cam[:, 2]
        return inside & (z >= self.near - r) & (z <= self.far + r)
