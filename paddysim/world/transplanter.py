"""A 4-row riding rice transplanter: procedural body, kinematic vehicle model with wheel
slip, and the pose estimate its controller sees (RTK-GPS fixes + dead reckoning).

Machine frame: origin on the water surface under the rear axle centre, x forward, y left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from paddysim.world.body import Part
from paddysim.world.bullet import rot_x, rot_z
from paddysim.world.gps import RtkGps

WHEELBASE = 1.15  # m
BODY_COLOUR = (0.85, 0.35, 0.1, 1.0)  # the orange of many transplanters
DARK = (0.12, 0.12, 0.12, 1.0)
GREY = (0.6, 0.6, 0.62, 1.0)
TRAY = (0.3, 0.55, 0.2, 1.0)


def build_parts() -> tuple[list[Part], np.ndarray, np.ndarray]:
    """Parts with their fixed poses (P, 3), (P, 3, 3) in the machine frame."""
    wheel_rot = rot_x(np.pi / 2)  # capsule axis along y
    spec: list[tuple[Part, tuple[float, float, float], np.ndarray]] = [
        (Part("chassis", "box", (0.95, 0.55, 0.12), BODY_COLOUR), (0.55, 0.0, 0.45), np.eye(3)),
        (Part("hood", "box", (0.35, 0.4, 0.22), BODY_COLOUR), (1.3, 0.0, 0.72), np.eye(3)),
        (Part("seat", "box", (0.2, 0.22, 0.08), DARK), (0.2, 0.0, 0.9), np.eye(3)),
        (Part("seat_back", "box", (0.04, 0.22, 0.18), DARK), (0.02, 0.0, 1.05), np.eye(3)),
        (Part("column", "capsule", (0.03, 0.5), DARK), (0.75, 0.0, 0.95), np.eye(3)),
        (Part("wheel_fl", "capsule", (0.33, 0.1), DARK), (WHEELBASE, 0.6, 0.2), wheel_rot),
        (Part("wheel_fr", "capsule", (0.33, 0.1), DARK), (WHEELBASE, -0.6, 0.2), wheel_rot),
        (Part("wheel_rl", "capsule", (0.45, 0.12), DARK), (0.0, 0.62, 0.25), wheel_rot),
        (Part("wheel_rr", "capsule", (0.45, 0.12), DARK), (0.0, -0.62, 0.25), wheel_rot),
        (Part("planter", "box", (0.35, 0.75, 0.25), GREY), (-0.75, 0.0, 0.45), np.eye(3)),
        (Part("trays", "box", (0.45, 0.7, 0.03), TRAY), (-0.65, 0.0, 0.95),
         np.array([[0.8, 0, 0.6], [0, 1, 0], [-0.6, 0, 0.8]])),
        (Part("float", "box", (0.5, 0.7, 0.03), GREY), (-0.8, 0.0, 0.03), np.eye(3)),
        (Part("mast_l", "box", (0.03, 0.03, 0.45), GREY), (1.62, 0.5, 0.9), np.eye(3)),
        (Part("mast_r", "box", (0.03, 0.03, 0.45), GREY), (1.62, -0.5, 0.9), np.eye(3)),
        (Part("crossbar", "box", (0.04, 0.6, 0.03), GREY), (1.65, 0.0, 1.33), np.eye(3)),
        (Part("camera", "box", (0.05, 0.04, 0.035), DARK), (1.72, 0.0, 1.3), np.eye(3)),
    ]
    parts = [s[0] for s in spec]
    return parts, np.array([s[1] for s in spec], float), np.array([s[2] for s in spec])


@dataclass
class VehicleState:
    """True pose (x, y m, yaw rad), speed (m/s) and steering angle (rad)."""

    x: float
    y: float
    yaw: float
    speed: float = 0.0
    steer: float = 0.0

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])

    def rotation(self) -> np.ndarray:
        return rot_z(self.yaw)


@dataclass
class Transplanter:
    """Kinematic bicycle with longitudinal slip and a wandering side-slip angle.

    ``step(dt, target_speed, steer_cmd)`` integrates the true state; ``estimate`` is the
    pose the controller sees: the last GPS fix, dead-reckoned with the commanded motion.
    """

    state: VehicleState
    gps: RtkGps
    rng: np.random.Generator
    accel_tau: float = 0.6  # s, first-order speed lag
    steer_rate: float = 0.8  # rad/s, steering actuator limit
    slip_long: float = 0.05
    slip_angle_sigma: float = 0.004  # rad, random-walk scale per sqrt(s)
    t: float = 0.0
    est_xy: np.ndarray = field(default_factory=lambda: np.zeros(2))
    est_yaw: float = 0.0
    _slip_angle: float = 0.0

    def __post_init__(self) -> None:
        self.est_xy = self.state.xy.copy()
        self.est_yaw = self.state.yaw

    def step(self, dt: float, target_speed: float, steer_cmd: float) -> None:
        st = self.state  # plain float arithmetic: this runs at every world step
        st.speed += (target_speed - st.speed) * min(1.0, dt / self.accel_tau)
        rate = self.steer_rate * dt
        st.steer += min(max(steer_cmd - st.steer, -rate), rate)
        v = st.speed * (1.0 - self.slip_long)
        self._slip_angle = 0.98 * self._slip_angle + self.slip_angle_sigma * math.sqrt(dt) * \
            float(self.rng.normal())
        course = st.yaw + self._slip_angle
        st.x += v * math.cos(course) * dt
        st.y += v * math.sin(course) * dt
        st.yaw += v / WHEELBASE * math.tan(st.steer) * dt
        self.t += dt
        # the controller's estimate: dead reckoning on the commanded (slip-free) motion
        ds = st.speed * dt
        self.est_xy = np.array([self.est_xy[0] + ds * math.cos(self.est_yaw),
                                self.est_xy[1] + ds * math.sin(self.est_yaw)])
        self.est_yaw += st.speed / WHEELBASE * math.tan(st.steer) * dt
        if not self.gps.due(self.t):
            return
        fix = self.gps.update(self.t, st.xy, st.yaw)
        if fix is not None:
            self.est_xy, self.est_yaw = fix.xy.copy(), fix.heading
