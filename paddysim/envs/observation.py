"""Observations: the K nearest obstacles as features, from the simulator or from deep SORT.

Both feature modes fill the same layout, so a policy trained on one runs on the other:

``obstacles`` (K, 11) float32, nearest first, rows of absent obstacles all zero:
  0 present (1/0) · 1 person · 2 water_buffalo (one-hot) ·
  3 x ahead · 4 y left (m, in the machine frame: origin under the rear axle) ·
  5 vx · 6 vy (m/s, the obstacle's velocity minus the machine's, machine frame) ·
  7 x1 · 8 y1 · 9 x2 · 10 y2 (its box in the camera image, divided by width / height;
  zeros when it is not in view)
``machine`` (3,) float32: speed (m/s), cross-track error (m, + = left), path progress
  (share of ``goal_distance`` done, 0..1).

Ground truth takes every actor the simulator has (also those the camera cannot see) and a
box projected from its bounding cylinder, in numpy (no rendering). Tracks take deep SORT's
confirmed tracks that have a ground position (the box's bottom centre on the water, from
the camera geometry); velocities are smoothed differences of those positions.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from paddysim.envs.geometry import rotate_to_machine, to_machine

FEATURES = 11
POS_LIMIT, VEL_LIMIT = 100.0, 20.0
_LOW = np.array([0, 0, 0, -POS_LIMIT, -POS_LIMIT, -VEL_LIMIT, -VEL_LIMIT, 0, 0, 0, 0],
                np.float32)
_HIGH = np.array([1, 1, 1, POS_LIMIT, POS_LIMIT, VEL_LIMIT, VEL_LIMIT, 1, 1, 1, 1], np.float32)
MACHINE_LOW = np.array([0.0, -10.0, 0.0], np.float32)
MACHINE_HIGH = np.array([5.0, 10.0, 1.0], np.float32)


def feature_space(k: int) -> spaces.Dict:
    return spaces.Dict({
        "obstacles": spaces.Box(np.tile(_LOW, (k, 1)), np.tile(_HIGH, (k, 1)), dtype=np.float32),
        "machine": spaces.Box(MACHINE_LOW, MACHINE_HIGH, dtype=np.float32),
    })


def image_space(width: int, height: int) -> spaces.Box:
    return spaces.Box(0, 255, (height, width, 3), dtype=np.uint8)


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


def projected_box(K: np.ndarray, world_from_camera: np.ndarray, width: int, height: int,
                  x: float, y: float, radius: float, top: float) -> tuple[float, ...]:
    """Normalised image box (x1, y1, x2, y2) of an upright cylinder (``radius``, from the
    water to ``top`` m) at (x, y), approximated from its axis: zeros when it lies behind the
    camera or outside the image. Plain float arithmetic: this runs every step."""
    r, t = world_from_camera[:3, :3], world_from_camera[:3, 3]
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    dx, dy = x - t[0], y - t[1]
    cam = []
    for dz in (-t[2], top - t[2]):  # the axis' foot and head in camera coordinates
        cam.append([dx * r[0, j] + dy * r[1, j] + dz * r[2, j] for j in range(3)])
    z = min(cam[0][2], cam[1][2]) - radius  # the nearest face
    if z <= 0.1:
        return (0.0, 0.0, 0.0, 0.0)
    us = [fx * c[0] / z + cx for c in cam]
    vs = [fy * c[1] / z + cy for c in cam]
    half = fx * radius / z
    x1, x2 = min(us) - half, max(us) + half
    y1, y2 = min(vs), max(vs)
    if x2 <= 0 or y2 <= 0 or x1 >= width or y1 >= height:
        return (0.0, 0.0, 0.0, 0.0)
    return (min(max(x1 / width, 0.0), 1.0), min(max(y1 / height, 0.0), 1.0),
            min(max(x2 / width, 0.0), 1.0), min(max(y2 / height, 0.0), 1.0))


def _fill(rows: np.ndarray, k: int) -> np.ndarray:
    """Rows (N, 11) → (K, 11): the K nearest (by x, y), clipped to the space's bounds."""
    out = np.zeros((k, FEATURES), np.float32)
    if len(rows):
        order = np.argsort(np.hypot(rows[:, 3], rows[:, 4]), kind="stable")[:k]
        out[:len(order)] = np.clip(rows[order], _LOW, _HIGH)
    return out


def machine_features(speed: float, cross_track: float, progress: float) -> np.ndarray:
    return np.clip(np.array([speed, cross_track, progress], np.float32), MACHINE_LOW,
                   MACHINE_HIGH)


class GroundTruthFeatures:
    """(K, 11) features of the simulator's actors (see the module docstring)."""

    def __init__(self, k: int, cam_cfg, actors: list) -> None:
        self.k, self.cam = k, cam_cfg
        self.K = cam_cfg.intrinsics()
        self.mount = cam_cfg.mount_rotation()

    def __call__(self, world, machine_velocity: np.ndarray) -> np.ndarray:
        st = world.machine.state
        cam = self.cam
        c, s = np.cos(st.yaw), np.sin(st.yaw)
        mvx, mvy = float(machine_velocity[0]), float(machine_velocity[1])
        pose = camera_pose(cam, st.xy, st.yaw, self.mount)
        rows = []
        for a in world.actors:
            m = a.motion
            dx, dy = m.x - st.x, m.y - st.y
            vx, vy = float(m.velocity[0]) - mvx, float(m.velocity[1]) - mvy
            person = 1.0 if a.class_name == "person" else 0.0
            box = projected_box(self.K, pose, cam.width, cam.height, m.x, m.y,
                                0.7 * a.radius, a.height)
            rows.append((1.0, person, 1.0 - person, c * dx + s * dy, -s * dx + c * dy,
                         c * vx + s * vy, -s * vx + c * vy, *box))
        return _fill(np.array(rows, float).reshape(-1, FEATURES), self.k)


class TrackFeatures:
    """(K, 11) features from deep SORT's confirmed tracks, with per-track velocity
    estimates (differences of ground positions between agent steps, smoothed)."""

    def __init__(self, k: int, dt: float, smoothing: float = 0.5) -> None:
        self.k, self.dt, self.smoothing = k, dt, smoothing
        self._last: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # id → (xy, velocity)

    def reset(self) -> None:
        self._last.clear()

    def __call__(self, tracks: list, machine_xy: np.ndarray, yaw: float,
                 machine_velocity: np.ndarray, width: int, height: int) -> np.ndarray:
        rows, seen = [], {}
        for t in tracks:
            if t.ground_xy is None:
                continue
            xy = np.asarray(t.ground_xy, float)
            prev = self._last.get(t.track_id)
            vel = np.zeros(2) if prev is None else \
                (1 - self.smoothing) * prev[1] + self.smoothing * (xy - prev[0]) / self.dt
            seen[t.track_id] = (xy, vel)
            rel = to_machine(xy, machine_xy, yaw)[0]
            rv = rotate_to_machine(vel - machine_velocity, yaw)[0]
            x1, y1, x2, y2 = t.box
            box = np.clip([x1 / width, y1 / height, x2 / width, y2 / height], 0.0, 1.0)
            person = float(t.class_id == 0)
            rows.append([1.0, person, 1.0 - person, rel[0], rel[1], rv[0], rv[1], *box])
        self._last = seen
        return _fill(np.array(rows, float).reshape(-1, FEATURES), self.k)
