"""The world: field, transplanter on its path, actors, camera — stepped at a fixed dt.

``World.step`` advances everything in numpy (vehicle, GPS, controller, actors); PyBullet
bodies are posed only by ``sync`` — before a render or a collision query — so stepping
without a camera costs microseconds. All randomness comes from the scenario's seed.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from paddysim.scenario import Scenario
from paddysim.sensors import conditions
from paddysim.sensors.camera import Camera, CameraConfig, Frame
from paddysim.util.rng import stream
from paddysim.world import triggers, yielding
from paddysim.world.actor import Actor, make_actor
from paddysim.world.body import KinematicBody
from paddysim.world.bullet import (
    BulletSession,
    connect,
    p,
    quiet_native_stdout,
    rot_z,
    warn_tiny_renderer,
)
from paddysim.world.field import Field, FieldConfig
from paddysim.world.frustum import Frustum
from paddysim.world.gps import RtkGps
from paddysim.world.jitter import CameraJitter
from paddysim.world.motion import Motion
from paddysim.world.path import PurePursuit, boustrophedon
from paddysim.world.transplanter import WHEELBASE, Transplanter, VehicleState, build_parts

PASS_WIDTH = 1.2  # m: 4 rows x 0.30 m


@dataclass
class MachineStatus:
    """What the machine knows of itself: arc length along the path (m), signed
    cross-track error (m, + = left), whether the path is done."""

    s: float
    cross_track: float
    on_straight: bool
    finished: bool


class World:
    """A live simulation of one scenario."""

    def __init__(self, scenario: Scenario, render: bool = True, use_egl: bool = True) -> None:
        with quiet_native_stdout():  # the EGL plugin prints driver banners while loading
            self._build(scenario, render, use_egl)
        if use_egl and not self.session.egl:
            warn_tiny_renderer()

    def _build(self, scenario: Scenario, render: bool, use_egl: bool) -> None:
        d = scenario.data
        self.scenario = scenario
        self.dt = float(d["time_step"])
        self.t = 0.0
        self.session: BulletSession = connect(self.dt, use_egl=use_egl)
        cid = self.session.client
        seed = scenario.seed
        tp = d["transplanter"]
        self.path = boustrophedon(np.array([tp["margin"], tp["margin"]]), tp["row_length"],
                                  PASS_WIDTH, tp["passes"])
        start_pass = min(tp["start_pass"], tp["passes"] - 1)
        s0 = float(self.path.pass_start[start_pass] + min(tp["start_along"],
                                                          tp["row_length"] - 0.1))
        start_xy, start_yaw = self.path.point_at(s0), self.path.heading_at(s0)
        self.start_xy, self.start_yaw, self._s0 = start_xy, start_yaw, s0
        self.target_speed = float(tp["speed"])
        gps_cfg = tp["gps"]
        gps = RtkGps(stream(seed, "gps"), sigma=gps_cfg["sigma"], rate=gps_cfg["rate"],
                     heading_sigma=gps_cfg["heading_sigma"], dropout=gps_cfg["dropout"])
        self.machine = Transplanter(VehicleState(*start_xy, start_yaw, speed=self.target_speed),
                                    gps, stream(seed, "slip"), slip_long=tp["slip"])
        self.follower = PurePursuit(self.path, WHEELBASE, lookahead=tp["lookahead"], s=s0)
        self.lateral_offset = 0.0
        reflect = bool(d["field"]["reflections"])
        fd = d["field"]
        self.field_cfg = FieldConfig(size=tuple(fd["size"]), water_rgb=tuple(fd["water_rgb"]),
                                     turbidity=fd["turbidity"],
                                     seedling_height=tuple(fd["seedling_height"]),
                                     seedling_rgb=tuple(fd["seedling_rgb"]))
        self.field = Field(cid, self.field_cfg, stream(seed, "field"),
                           self._planted_regions(start_pass, s0))
        parts, self._machine_pos, self._machine_rot = build_parts()
        self.machine_body = KinematicBody(cid, parts, reflect=reflect)
        self.actors: list[Actor] = []
        looks_rng = stream(seed, "looks")
        for spec in d["actors"]:
            motion = self._motion(spec, stream(seed, f"actor-{spec['id']}"))
            overrides = {k: spec[k] for k in ("height", "hat", "shoulder", "looks")
                         if spec[k] is not None}
            self.actors.append(make_actor(cid, spec["id"], spec["kind"], motion, looks_rng,
                                          reflect, overrides))
        self._by_id = {a.actor_id: a for a in self.actors}
        self._yielding = {spec["id"] for spec in d["actors"] if spec.get("yield")}
        # a trigger context is built each step only where some step waits on one
        self._triggered = any(st.get("when") for spec in d["actors"] for st in spec["script"])
        self._uid_to_actor = self._uid_lookup()
        cam = d["camera"]
        self.camera_cfg = CameraConfig(width=cam["width"], height=cam["height"],
                                       hfov_deg=cam["hfov_deg"], mount_height=cam["mount_height"],
                                       pitch_deg=cam["pitch_deg"], rate=cam["rate"])
        # scene conditions (None without a conditions block: the render as it is); the
        # machine's and the actors' parts cast their shadows
        self.conditions = conditions.resolve(d.get("conditions"), d["sun"]["direction"],
                                             start_yaw, seed)
        self.camera = Camera(cid, self.session.renderer, self.camera_cfg, self.field.water_uid,
                             ripples=bool(fd["ripples"]) and reflect,
                             light_direction=tuple(d["sun"]["direction"]),
                             conditions=self.conditions,
                             shadow_casters=lambda: [self.machine_body,
                                                     *(a.body for a in self.actors)]
                             ) if render else None
        self.jitter = CameraJitter(cam["jitter_pitch_deg"], cam["jitter_roll_deg"],
                                   stream(seed, "camera-jitter"))
        self.frame_index = 0
        self.collided = False

    # --- construction helpers -------------------------------------------------------
    def to_field(self, ahead_left: list[float]) -> np.ndarray:
        """Scenario coordinates ([ahead, left] m from the machine's start) → field (x, y)."""
        return self.start_xy + rot_z(self.start_yaw)[:2, :2] @ np.asarray(ahead_left, float)

    def _motion(self, spec: dict, rng: np.random.Generator) -> Motion:
        steps: list[tuple] = []
        for st in spec["script"]:
            if st.get("when"):
                steps.append(("when", triggers.condition(st["when"], self._along_of)))
            if st["walk_to"] is not None:
                steps.append(("walk_to", self.to_field(st["walk_to"]), st["speed"] or
                              (0.9 if spec["kind"] == "farmer" else 0.7)))
            elif st["pause"] is not None:
                hold = "delay" if st.get("delay") else "hold"  # a delay is not counted
                steps.append((hold, st["posture"] or "stand", st["pause"]))
            elif st["posture"] is not None:
                steps.append(("hold", st["posture"], st["for"] or 0.0))
            elif st["turn_to"] is not None:
                steps.append(("turn_to", self.start_yaw + np.radians(st["turn_to"]),
                              st["for"] or 0.0))
            elif st["wander"] is not None:
                w = st["wander"]
                steps.append(("wander", w["radius"], w["for"], w["speed"]))
            elif st["follow"] is not None:
                f = st["follow"]
                steps.append(("follow", f["actor"], f["distance"], f["for"], f["speed"]))
        x, y = self.to_field(spec["start"])
        posture = spec["posture"] or "stand"
        return Motion(x, y, self.start_yaw + np.radians(spec["heading"]), steps, rng,
                      posture=posture)

    def _along_of(self, ahead_left: list[float]) -> float:
        """A scenario point's arc length (m) along the path from the machine's start."""
        hint = self._s0 + max(float(ahead_left[0]), 0.0)
        return self.path.project(self.to_field(ahead_left), hint)[0] - self._s0

    def _planted_regions(self, start_pass: int, s0: float) -> list[tuple[float, ...]]:
        tp = self.scenario.data["transplanter"]
        m, length = tp["margin"], tp["row_length"]
        regions = []
        if start_pass > 0:
            regions.append((m, m - PASS_WIDTH / 2, m + length,
                            m - PASS_WIDTH / 2 + start_pass * PASS_WIDTH))
        along = s0 - self.path.pass_start[start_pass] - 2.0  # behind the planting unit
        if along > 6.0:
            y0 = m - PASS_WIDTH / 2 + start_pass * PASS_WIDTH
            if start_pass % 2 == 0:
                regions.append((m, y0, m + along, y0 + PASS_WIDTH))
            else:
                regions.append((m + length - along, y0, m + length, y0 + PASS_WIDTH))
        return regions

    def _uid_lookup(self) -> np.ndarray:
        """uid → actor index (-1 for anything else), for the segmentation mask."""
        uids = [u for a in self.actors for u in a.body.uids]
        lut = np.full(max([*uids, self.field.water_uid, 0]) + 2, -1, dtype=np.int32)
        for i, actor in enumerate(self.actors):
            lut[actor.body.uids] = i
        return lut

    # --- stepping ---------------------------------------------------------------------
    def actor(self, actor_id: int) -> Actor | None:
        return self._by_id.get(actor_id)

    def _position_of(self, actor_id: int) -> np.ndarray | None:
        a = self._by_id.get(actor_id)
        return None if a is None else a.motion.xy

    def _script_done(self, actor_id: int) -> int:
        a = self._by_id.get(actor_id)
        return 0 if a is None else a.motion.script_done

    def _trigger_context(self, x0: float, y0: float) -> triggers.TriggerContext:
        """The read-only state ``when`` steps check, after the machine's move from
        (x0, y0): time at the end of this step, pose, velocity, path distance."""
        st = self.machine.state
        along = self.path.project(st.xy, self.follower.s)[0] - self._s0
        return triggers.TriggerContext(self.t + self.dt, st.x, st.y, st.yaw,
                                       (st.x - x0) / self.dt, (st.y - y0) / self.dt, along,
                                       self._script_done)

    def status(self) -> MachineStatus:
        s, cross = self.path.project(self.machine.state.xy, self.follower.s)
        i = min(bisect.bisect_left(self.path.arc_lengths, s), len(self.path.s) - 1)
        return MachineStatus(s, cross, bool(self.path.straight[i]),
                             s >= self.path.length - 0.05)

    def step(self, target_speed: float | None = None) -> None:
        """Advance one fixed time step: controller, vehicle, GPS, actors."""
        speed = self.target_speed if target_speed is None else target_speed
        if self.follower.s >= self.path.length - 0.3:
            speed = 0.0
        steer = self.follower.steer(self.machine.est_xy, self.machine.est_yaw,
                                    self.lateral_offset)
        st = self.machine.state
        x0, y0 = st.x, st.y
        self.machine.step(self.dt, speed, steer)
        context = self._trigger_context(x0, y0) if self._triggered else None
        for actor in self.actors:
            if actor.actor_id in self._yielding:
                before = (actor.motion.x, actor.motion.y)
                actor.step(self.dt, self._position_of, context)
                yielding.apply(actor, before, (st.x, st.y), st.yaw, self.dt)
            else:
                actor.step(self.dt, self._position_of, context)
        self.t += self.dt

    def sync(self, frustum: Frustum | None = None) -> None:
        """Pose every PyBullet body for the current state; with a camera ``frustum``, the
        parts it cannot see are parked instead (a render's sync, not a collision query's)."""
        st = self.machine.state
        self.machine_body.set_pose(np.array([st.x, st.y, 0.0]), st.rotation(),
                                   self._machine_pos, self._machine_rot, frustum)
        for actor in self.actors:
            actor.sync(frustum)

    def camera_pose(self) -> np.ndarray:
        assert self.camera is not None
        pose = self.camera.pose(self.machine.state.xy, self.machine.state.yaw)
        if self.jitter.active:
            pose[:3, :3] = pose[:3, :3] @ self.jitter.rotation(self.t)
        return pose

    def render(self) -> Frame:
        """Sync the bodies and render the camera frame for the current time."""
        if self.camera is None:
            raise RuntimeError("this world was built with render=False")
        pose = self.camera_pose()
        frustum = self.camera.frustum(pose)
        self.sync(frustum)
        self.field.update_lod(pose[:2, 3], frustum)
        frame = self.camera.render(self.frame_index, self.t, pose)
        self.frame_index += 1
        return frame

    @property
    def uid_to_actor(self) -> np.ndarray:
        return self._uid_to_actor

    def min_distances(self, query_radius: float = 3.0) -> np.ndarray:
        """The gap (m) between the machine's body and each actor's body (N,): the smallest
        distance between any solid part of the machine (chassis, hood, wheels, planter,
        float, masts, crossbar, camera) and any solid part of the actor (torso, limbs,
        head; a buffalo's body, legs, neck and head), 0 when they touch or overlap.

        Exact (PyBullet closest points) where the gap may be ``query_radius`` m or less:
        part pairs are taken in order of a lower bound (part centres' distance minus both
        bounding radii, less a slack for PyBullet's collision margin), stopping once the
        bound exceeds the best distance found — the same minimum as querying every pair,
        for a few queries instead of parts x parts. Beyond, a lower bound with no query:
        the actor's root to the machine's footprint rectangle, less the actor's reach
        (:func:`_reach`), never more than the true gap."""
        st = self.machine.state
        lo, hi = self._footprint()
        c, s = math.cos(st.yaw), math.sin(st.yaw)
        out = np.empty(len(self.actors))
        machine_synced = False
        for i, actor in enumerate(self.actors):
            m = actor.motion
            dx, dy = m.x - st.x, m.y - st.y
            ahead, left = c * dx + s * dy, -s * dx + c * dy
            outside = math.hypot(max(lo[0] - ahead, 0.0, ahead - hi[0]),
                                 max(lo[1] - left, 0.0, left - hi[1]))
            bound = outside - _reach(actor)
            if bound > query_radius:
                out[i] = bound
                continue
            if not machine_synced:
                self.machine_body.set_pose(np.array([st.x, st.y, 0.0]), st.rotation(),
                                           self._machine_pos, self._machine_rot,
                                           solid_only=True)
                machine_synced = True
            actor.sync(solid_only=True)
            within = query_radius + 1.0
            best = _closest(self.machine_body, actor.body, within, self.session.client)
            # none within reach of the query: the gap is more than ``within``
            out[i] = max(best, 0.0) if math.isfinite(best) else max(bound, within)
        return out

    def _footprint(self) -> tuple[np.ndarray, np.ndarray]:
        """The machine's footprint: (ahead, left) corners (2,), (2,) m of the rectangle
        around its solid parts in the machine frame, widened by ``_FOOTPRINT_SLACK``."""
        if getattr(self, "_footprint_box", None) is None:
            body = self.machine_body
            pts = [body.parts[i].sample_points()[0] @ self._machine_rot[i].T
                   + self._machine_pos[i] for i in body.solid_parts.tolist()]
            xy = np.concatenate(pts)[:, :2]
            self._footprint_box = (xy.min(axis=0) - _FOOTPRINT_SLACK,
                                   xy.max(axis=0) + _FOOTPRINT_SLACK)
        return self._footprint_box

    def close(self) -> None:
        self.session.close()

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


#: m subtracted from the part-pair lower bound in :func:`_closest`: PyBullet's collision
#: margin and the tessellation of the bounding radii's sample points.
_BOUND_SLACK = 0.1

#: m added around the machine's footprint: the tessellation of its capsules' sample points.
_FOOTPRINT_SLACK = 0.03

#: an actor's horizontal reach from its root (m) per unit of its height (a farmer's
#: standing height, a buffalo's shoulder height), over every posture and gait phase: a
#: bound with a margin over the largest reach of the parts as built (0.43 x height for a
#: farmer, 1.17 x shoulder height for a buffalo), checked in the tests.
_REACH_PER_HEIGHT = {"farmer": 0.5, "buffalo": 1.3}


def _reach(actor: Actor) -> float:
    """How far (m, horizontally) an actor's solid parts can be from its root."""
    return _REACH_PER_HEIGHT[actor.kind] * actor.height


def _closest(a, b, within: float, client: int) -> float:
    """The smallest closest-point distance (m) between the colliding parts of two
    :class:`KinematicBody` objects, or inf when none is within ``within`` m."""
    pa, pb = a.solid_parts, b.solid_parts
    if not len(pa) or not len(pb):
        return math.inf
    gap = np.linalg.norm(a.world_pos[pa][:, None, :] - b.world_pos[pb][None, :, :], axis=2)
    bound = gap - a.part_radius[pa][:, None] - b.part_radius[pb][None, :] - _BOUND_SLACK
    order = np.argsort(bound, axis=None, kind="stable")
    flat = bound.ravel()
    best, n_b = math.inf, len(pb)
    for k in order.tolist():
        if flat[k] > min(best, within):
            break
        ua, ub = a.uids[pa[k // n_b]], b.uids[pb[k % n_b]]
        for pt in p.getClosestPoints(ua, ub, within, physicsClientId=client):
            best = min(best, pt[8])
    return best
