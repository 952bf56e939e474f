"""Ground positions of the box bottom centre through a calibrated camera."""

from __future__ import annotations

import numpy as np
from tracking_helpers import box, frame, unit

from perception.tracking import CameraModel, Tracker, TrackerConfig

K = np.array([[500.0, 0, 320], [0, 500.0, 240], [0, 0, 1]])


def _camera() -> CameraModel:
    """Camera 2 m above the origin looking along +y (world), tilted 90°: OpenCV axes
    x_c = x_w, y_c = -z_w, z_c = y_w."""
    pose = np.eye(4)
    pose[:3, :3] = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])
    pose[:3, 3] = [0, 0, 2.0]
    return CameraModel(K, pose)


def test_pixel_to_ground() -> None:
    cam = _camera()
    # A point 10 m ahead on the ground projects 500 * 2 / 10 = 100 px below the centre.
    np.testing.assert_allclose(cam.pixels_to_ground([[320, 340]]), [[0.0, 10.0]], atol=1e-9)
    assert np.isnan(cam.pixels_to_ground([[320, 100]])).all()  # above the horizon
    inv = CameraModel.from_camera_from_world(K, np.linalg.inv(cam.world_from_camera))
    np.testing.assert_allclose(inv.pixels_to_ground([[420, 340]]), [[2.0, 10.0]], atol=1e-9)


def test_tracker_outputs_ground_xy() -> None:
    tr = Tracker(TrackerConfig(min_confidence=0.0, camera=_camera()))
    for _ in range(3):
        out = tr.update(*frame([box(320, 290, 40, 100)], [unit(0)]))  # bottom at v = 340
    np.testing.assert_allclose(out[0].ground_xy, (0.0, 10.0), atol=1e-6)
    assert Tracker(TrackerConfig(min_confidence=0.0)).update(*frame([box(1, 1)], [unit(0)])) == []
