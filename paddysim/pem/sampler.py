"""Tracks-like observations drawn from ground truth through a perception error model.

:class:`PemTracks` is called once per agent step (one camera frame) with the world; it
returns objects with the attributes :class:`paddysim.envs.observation.TrackFeatures` reads
from deep SORT's tracks (``track_id``, ``box`` x1, y1, x2, y2 px, ``ground_xy`` m,
``class_id``), so ``obs="pem"`` has the layout of ``obs="tracks"``. Per actor:

1. its body (an upright cylinder) is projected into the camera (no rendering); the share of
   the projection inside the image stands for the visibility; out of view = not detected;
2. it is detected with the model's probability for its class, posture, range and visibility;
3. a tracker emulation: an untracked object gets a track a sampled confirmation delay
   after its first detection; a tracked object is output while detected (and, with the
   coasting probability, for one missed frame), loses its track with the loss probability
   (then needs a new confirmation) and switches id with the switch probability; a track
   unseen for more than ``max_age`` frames is gone;
4. the output box is the projected box with the fitted box noise (an AR(1) process per
   track, so errors persist as a Kalman-filtered track's do), clipped to the image; its
   ground position is the bottom centre back-projected onto the water, as the real stack
   does, so a truncated box near the machine misplaces the object just as it does there.

False tracks are born at the fitted rate per minute, live a sampled number of frames and
sit at a sampled box. Every draw comes from the generator given at construction.

A version 2 model changes three steps (a version 1 model samples exactly as before):
the visibility is the cheap occlusion stand-in of :mod:`paddysim.pem.visibility` (the
in-image share times the share not hidden behind nearer actors); a detection depends on
the previous frame's through the miss chain (:mod:`paddysim.pem.chain`); and the box's
four edges move by the fitted bias and spread of the actor's class and range bin
(:mod:`paddysim.pem.edges`), through a standardised AR(1) state per track. Where the
body runs past the image's bottom edge and the model has a ``box_border`` part, the box's
bottom is drawn from its fitted quantiles through the same state instead
(:mod:`paddysim.pem.border`), not clipped onto the last row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from paddysim.envs.geometry import camera_pose
from paddysim.pem import bins
from paddysim.pem.chain import p_hit
from paddysim.pem.edges import undo_offsets
from paddysim.pem.model import PerceptionErrorModel
from paddysim.pem.visibility import stand_in


@dataclass
class PemTrack:
    track_id: int
    box: tuple[float, float, float, float]  # x1, y1, x2, y2 px
    ground_xy: tuple[float, float] | None  # m, field frame
    class_id: int  # 0 person, 1 water_buffalo


@dataclass
class _State:
    confirmed: bool = False
    pending: int | None = None  # frames left until a new track is confirmed
    misses: int = 0
    output: bool = False
    detected: bool = False
    track_id: int = 0
    noise: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    seen_before: bool | None = None  # detected in the previous frame (None: not in view)


def cylinder_box(K: np.ndarray, pose: np.ndarray, x: float, y: float, radius: float,
                 top: float) -> tuple[float, float, float, float] | None:
    """Unclipped pixel box (x1, y1, x2, y2) of an upright cylinder from the water to ``top``
    m at (x, y) (the same approximation as the ground-truth features); None behind the
    camera."""
    r, t = pose[:3, :3], pose[:3, 3]
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    dx, dy = x - t[0], y - t[1]
    us, vs, zs = [], [], []
    for dz in (-t[2], top - t[2]):
        c0 = dx * r[0, 0] + dy * r[1, 0] + dz * r[2, 0]
        c1 = dx * r[0, 1] + dy * r[1, 1] + dz * r[2, 1]
        c2 = dx * r[0, 2] + dy * r[1, 2] + dz * r[2, 2]
        us.append(c0)
        vs.append(c1)
        zs.append(c2)
    z = min(zs) - radius
    if z <= 0.1:
        return None
    half = fx * radius / z
    u = [fx * a / z + cx for a in us]
    v = [fy * b / z + cy for b in vs]
    return (min(u) - half, min(v), max(u) + half, max(v))


def ground_point(K: np.ndarray, pose: np.ndarray, u: float, v: float
                 ) -> tuple[float, float] | None:
    """Where the ray of pixel (u, v) meets the water (z = 0), m; None above the horizon."""
    a, b = (u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1]
    r, t = pose[:3, :3], pose[:3, 3]
    wx = r[0, 0] * a + r[0, 1] * b + r[0, 2]
    wy = r[1, 0] * a + r[1, 1] * b + r[1, 2]
    wz = r[2, 0] * a + r[2, 1] * b + r[2, 2]
    if wz >= -1e-9:
        return None
    s = -t[2] / wz
    return (t[0] + s * wx, t[1] + s * wy)


class TrackerEmulation:
    """Step 3 of the module docstring for one object's :class:`_State`: confirmation
    delay, output while detected, one-frame coasting, loss and id switches. Shared by the
    env's sampler and the per-variable validation's replay of ground truth."""

    def __init__(self, model: PerceptionErrorModel, rng: np.random.Generator) -> None:
        self.model, self.rng = model, rng
        self._next_id = 1

    def new_id(self) -> int:
        self._next_id += 1
        return self._next_id - 1

    def _delay(self) -> int:
        m = self.model
        return int(m.delay_values[self.rng.choice(len(m.delay_values), p=m.delay_p)])

    def step(self, s: _State, detected: bool, u: list[float]) -> bool:
        """Advance ``s`` by one frame (``u``: this object's uniform draws, [1..3] used);
        True when a track is output."""
        m = self.model
        was_output, was_detected = s.output, s.detected
        s.detected = detected
        if s.confirmed:
            if detected:
                s.misses = 0
                if u[1] < m.p_loss:  # lost: a new track must be confirmed
                    s.confirmed, s.pending = False, self._delay()
                    s.output = False
                    return False
                if u[2] < m.p_switch:
                    s.track_id = self.new_id()
                s.output = True
                return True
            s.misses += 1
            if s.misses > m.max_age:
                s.confirmed, s.pending = False, None
            s.output = s.misses == 1 and was_output and was_detected and u[3] < m.p_coast
            return s.output
        s.output = False
        if detected and s.pending is None:
            s.pending = self._delay()
        if s.pending is not None:
            if s.pending <= 0:
                s.confirmed, s.pending, s.misses = True, None, 0
                s.track_id = self.new_id()
                s.output = detected
                return s.output
            s.pending -= 1
        return False


def detect_draw(model: PerceptionErrorModel, s: _State, class_name: str, posture: str,
                range_m: float, visibility: float, u0: float) -> bool:
    """Whether the object is detected this frame (``u0`` uniform): the detection table's
    probability, through the miss chain for a version 2 model; updates ``s.seen_before``."""
    p = model.p_detect(class_name, posture, range_m, visibility)
    if model.miss_lam is not None:
        p = p_hit(p, model.miss_lam[bins.range_bin(range_m)], s.seen_before)
    detected = u0 < p
    s.seen_before = detected
    return detected


def edge_step(model: PerceptionErrorModel, s: _State, z: list[float]) -> None:
    """Advance the track's standardised AR(1) edge state by one frame (``z``: 4 normals)."""
    rho = model.edges.rho
    s.noise = tuple(rho[j] * s.noise[j] + math.sqrt(1.0 - rho[j] ** 2) * z[j]
                    for j in range(4))


def edge_offsets(model: PerceptionErrorModel, s: _State, class_name: str,
                 range_m: float) -> list[float]:
    """The edge errors (x1/w, y1/h, x2/w, y2/h of the reference box) of this frame."""
    mean, std = model.edges.lookup(class_name, bins.range_bin(range_m))
    return [mean[j] + std[j] * s.noise[j] for j in range(4)]


def cut_bottom(model: PerceptionErrorModel, s: _State, ref, class_name: str,
               range_m: float, image_height: float) -> float | None:
    """The box bottom (px) where the reference box ``ref`` ends below the image: the
    model's ``box_border`` quantiles at the track's bottom-edge state; else None."""
    if model.border is None or ref[3] <= image_height:
        return None
    share = model.border.share(class_name, bins.range_bin(range_m), s.noise[3])
    return None if share is None else share * image_height


def box_bottom(model: PerceptionErrorModel, s: _State, ref, y2_error: float,
               class_name: str, range_m: float, image_height: float) -> float:
    """The output box's bottom (px, before clipping) for the reference box ``ref``: the
    cut body's (:func:`cut_bottom`) where there is one, else ``ref``'s bottom moved by the
    edge error ``y2_error`` (units of its height)."""
    cut = cut_bottom(model, s, ref, class_name, range_m, image_height)
    return cut if cut is not None else ref[3] + y2_error * (ref[3] - ref[1])


class PemTracks:
    """Per-episode sampler (see the module docstring); ``rng`` seeds every draw."""

    def __init__(self, model: PerceptionErrorModel, cam_cfg, dt: float,
                 rng: np.random.Generator) -> None:
        self.model, self.cam, self.dt, self.rng = model, cam_cfg, dt, rng
        self.K = cam_cfg.intrinsics()
        self.mount = cam_cfg.mount_rotation()
        self.w, self.h = float(cam_cfg.width), float(cam_cfg.height)
        self._states: dict[int, _State] = {}
        self._false: list[list] = []  # [track id, frames left, box px]
        self._emu = TrackerEmulation(model, rng)
        self._false_p = model.false_per_minute * dt / 60.0
        rho = np.array(model.noise_rho)
        self._rho = model.noise_rho
        self._innov = (np.sqrt(1.0 - rho ** 2) * np.array(model.noise_std)).tolist()
        self._std = model.noise_std

    def _new_id(self) -> int:
        return self._emu.new_id()

    def __call__(self, world) -> list[PemTrack]:
        st = world.machine.state
        pose = camera_pose(self.cam, st.xy, st.yaw, self.mount)
        cam_x, cam_y = pose[0, 3], pose[1, 3]
        m, rng = self.model, self.rng
        n = len(world.actors)
        u = rng.random((n, 4)).tolist()
        z = rng.standard_normal((n, 4)).tolist()
        v2 = m.version >= 2
        boxes = [cylinder_box(self.K, pose, a.motion.x, a.motion.y, 0.7 * a.radius, a.height)
                 for a in world.actors]
        ranges = [math.hypot(a.motion.x - cam_x, a.motion.y - cam_y) for a in world.actors]
        vis_v2 = stand_in(boxes, ranges, self.w, self.h) if v2 else None
        out: list[PemTrack] = []
        for i, a in enumerate(world.actors):
            s = self._states.get(a.actor_id)
            if s is None:
                s = self._states[a.actor_id] = _State()
            mo = a.motion
            box = boxes[i]
            detected, vis, in_image = False, 0.0, False
            if box is not None:
                x1, y1 = max(box[0], 0.0), max(box[1], 0.0)
                x2, y2 = min(box[2], self.w), min(box[3], self.h)
                area = (box[2] - box[0]) * (box[3] - box[1])
                if x2 > x1 and y2 > y1 and area > 0:
                    in_image = True
                    if v2:
                        vis = vis_v2[i]
                        detected = detect_draw(m, s, a.class_name, mo.posture, ranges[i], vis,
                                               u[i][0])
                    else:
                        vis = (x2 - x1) * (y2 - y1) / area
                        detected = u[i][0] < m.p_detect(a.class_name, mo.posture, ranges[i],
                                                        vis)
            if v2 and not in_image:
                s.seen_before = None  # out of view: the chain restarts from the marginal
            output = self._emu.step(s, detected, u[i])
            # the box noise runs on every frame, so a track's errors stay correlated
            if v2:
                edge_step(m, s, z[i])
                if output and in_image:
                    out.append(self._observed_edges(s, box, pose, a.class_name, ranges[i]))
                continue
            s.noise = tuple(self._rho[j] * s.noise[j] + self._innov[j] * z[i][j]
                            for j in range(4))
            if output and vis > 0:
                out.append(self._observed(s, box, pose, a.class_name))
        out.extend(self._false_tracks(pose))
        return out

    def _observed(self, s: _State, box, pose, class_name: str) -> PemTrack:
        mu = self.model.noise_mean
        w, h = box[2] - box[0], box[3] - box[1]
        e = s.noise
        cx = 0.5 * (box[0] + box[2]) + (mu[0] + e[0]) * w
        bottom = box[3] + (mu[1] + e[1]) * h
        nw, nh = w * math.exp(mu[2] + e[2]), h * math.exp(mu[3] + e[3])
        x1, x2 = max(cx - nw / 2, 0.0), min(cx + nw / 2, self.w)
        y1, y2 = max(bottom - nh, 0.0), min(bottom, self.h)
        ground = ground_point(self.K, pose, 0.5 * (x1 + x2), y2) if x2 > x1 and y2 > y1 \
            else None
        return PemTrack(s.track_id, (x1, y1, x2, y2), ground,
                        0 if class_name == "person" else 1)

    def _observed_edges(self, s: _State, box, pose, class_name: str, range_m: float
                        ) -> PemTrack:
        """Version 2: each edge of the projected box moved by the class and range bin's
        bias and spread (the bottom of a cut body from ``box_border``), then clipped to
        the image."""
        e = edge_offsets(self.model, s, class_name, range_m)
        if self.model.geometry is not None:  # the cylinder → where the amodal box is
            box = undo_offsets(box, self.model.geometry.lookup(class_name,
                                                               bins.range_bin(range_m)))
        w, h = box[2] - box[0], box[3] - box[1]
        x1, y1 = box[0] + e[0] * w, box[1] + e[1] * h
        x2 = box[2] + e[2] * w
        y2 = box_bottom(self.model, s, box, e[3], class_name, range_m, self.h)
        x1, x2 = max(min(x1, x2), 0.0), min(max(x1, x2), self.w)
        y1, y2 = max(min(y1, y2), 0.0), min(max(y1, y2), self.h)
        ground = ground_point(self.K, pose, 0.5 * (x1 + x2), y2) if x2 > x1 and y2 > y1 \
            else None
        return PemTrack(s.track_id, (x1, y1, x2, y2), ground,
                        0 if class_name == "person" else 1)

    def _false_tracks(self, pose) -> list[PemTrack]:
        m = self.model
        if self._false_p > 0 and len(m.false_boxes) and self.rng.random() < self._false_p:
            b = m.false_boxes[self.rng.integers(len(m.false_boxes))]
            life = int(m.false_durations[self.rng.integers(len(m.false_durations))])
            self._false.append([self._new_id(), life,
                                (b[0] * self.w, b[1] * self.h, b[2] * self.w, b[3] * self.h)])
        out = []
        for item in self._false:
            tid, _, (x1, y1, x2, y2) = item
            out.append(PemTrack(tid, (x1, y1, x2, y2),
                                ground_point(self.K, pose, 0.5 * (x1 + x2), y2), 0))
            item[1] -= 1
        self._false = [f for f in self._false if f[1] > 0]
        return out
