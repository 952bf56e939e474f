"""Observation modes of PaddyAvoid (env setting ``obs``), one class each, built by type.

As in highway-env, the env holds one :class:`ObservationType` made by
:func:`observation_factory` from its config; the type gives the observation space
(``space()``) and, per agent step, what the agent sees (``observe(status)``).
:data:`OBSERVATIONS` is the registry (the settings schema takes its choices from it):

- ``ground_truth`` (:class:`GroundTruthObservation`): every actor the simulator has (also
  those the camera cannot see), with a box projected from its bounding cylinder, in numpy
  (no rendering).
- ``tracks`` (:class:`TracksObservation`): deep SORT's confirmed tracks that have a ground
  position (the box's bottom centre on the water, from the camera geometry), on the
  rendered camera frame; velocities are smoothed differences of those positions.
- ``pem`` (:class:`PemObservation`): tracks drawn from a perception error model
  (:mod:`paddysim.pem`) instead of rendering and detecting, read like ``tracks``.
- ``image`` (:class:`ImageObservation`): the camera frame, ``Box(0, 255, (H, W, 3),
  uint8)`` with ``image_size = [W, H]``.

The three feature modes fill the same layout, so a policy trained on one runs on another:

``obstacles`` (K, 11) float32, nearest first, rows of absent obstacles all zero:
  0 present (1/0) · 1 person · 2 water_buffalo (one-hot) ·
  3 x ahead · 4 y left (m, in the machine frame: origin under the rear axle) ·
  5 vx · 6 vy (m/s, the obstacle's velocity minus the machine's, machine frame) ·
  7 x1 · 8 y1 · 9 x2 · 10 y2 (its box in the camera image, divided by width / height;
  zeros when it is not in view)
``machine`` (3,) float32: speed (m/s), cross-track error (m, + = left), path progress
  (share of ``goal_distance`` done, 0..1).
``memory`` (5,) float32, with ``memory: true`` only: the blind-zone memory
  (:mod:`paddysim.envs.memory`).

With ``obs_layout: flat`` (:data:`LAYOUTS`; for learners that expect a vector) a feature
mode gives one ``Box`` (N,) float32 instead of the dict: the parts concatenated in the
order of :data:`FLAT_ORDER`, each flattened row by row, with the dict's bounds
(:func:`flat_slices` gives each part's slice):

- ``[0, 11 K)``: ``obstacles``, obstacle i's 11 features at ``[11 i, 11 i + 11)``;
- ``[11 K, 11 K + 3)``: ``machine``;
- ``[11 K + 3, 11 K + 8)``: ``memory`` (with ``memory: true`` only).

N = 11 K + 3 (+ 5 with memory); K = ``max_obstacles``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from paddysim.envs import memory as blind_memory
from paddysim.envs.geometry import camera_pose, rotate_to_machine, to_machine
from paddysim.envs.registry import registered
from perception.errors import InputError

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


LAYOUTS = ("dict", "flat")  # env setting obs_layout of the feature modes
FLAT_ORDER = ("obstacles", "machine", "memory")  # the parts of the flat layout, in order


def flat_slices(space: spaces.Dict) -> dict[str, slice]:
    """Each part's slice of the flat vector of a feature Dict ``space`` (order
    :data:`FLAT_ORDER`)."""
    out, start = {}, 0
    for key in FLAT_ORDER:
        if key in space.spaces:
            n = int(np.prod(space.spaces[key].shape))
            out[key], start = slice(start, start + n), start + n
    return out


def flat_space(space: spaces.Dict) -> spaces.Box:
    """The flat ``Box`` (N,) float32 of a feature Dict ``space``: its parts' bounds
    concatenated in :data:`FLAT_ORDER`."""
    keys = [k for k in FLAT_ORDER if k in space.spaces]
    low = np.concatenate([space.spaces[k].low.ravel() for k in keys]).astype(np.float32)
    high = np.concatenate([space.spaces[k].high.ravel() for k in keys]).astype(np.float32)
    return spaces.Box(low, high, dtype=np.float32)


def flatten(parts: dict) -> np.ndarray:
    """A feature observation (or any mapping of its parts, e.g. per-feature factors) as one
    float32 vector (N,), its parts in :data:`FLAT_ORDER`, each flattened row by row."""
    return np.concatenate([np.asarray(parts[k], np.float32).ravel() for k in FLAT_ORDER
                           if k in parts])


def image_space(width: int, height: int) -> spaces.Box:
    return spaces.Box(0, 255, (height, width, 3), dtype=np.uint8)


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


class ObservationType:
    """One observation mode of the env: its space and, per step, what the agent sees.

    After each ``observe`` the type also holds what the step's ``info`` reports of it:
    ``tracks`` (the tracks perception output, empty without perception), ``frame_truth``
    (the ground truth of the rendered frame, or None) and ``frame`` (the camera frame it
    rendered, or None; the env's ``render()`` reuses it).
    """

    name: ClassVar[str]
    renders: ClassVar[bool] = False  # whether the world must render camera frames

    def __init__(self, env, config: dict) -> None:
        """``env``: the PaddyAvoid env (its scenario, ``dt`` in s and ``cruise_speed`` in
        m/s are set); ``config``: the env's checked config."""
        self.env, self.config = env, config
        self.tracks: list = []
        self.frame_truth: list | None = None
        self.frame = None

    @staticmethod
    def camera_size(config: dict) -> tuple[int, int] | None:
        """Camera (W, H) px the scenario is rendered at; None keeps the scenario's."""
        return None

    def space(self) -> spaces.Space:
        """The gymnasium observation space."""
        raise NotImplementedError

    def reset(self, seed: int) -> None:
        """Start an episode; ``env.world`` is built, ``seed`` is the episode's world seed."""

    def observe(self, status) -> Any:
        """The observation of the world as it is now (``status``: ``World.status()``)."""
        raise NotImplementedError


class FeatureObservation(ObservationType):
    """Base of the feature modes: ``obstacles`` (K, 11), ``machine`` (3,) and, with
    ``memory: true``, ``memory`` (5,), as a Dict or (``obs_layout: flat``) one vector; a
    mode supplies :meth:`obstacles`."""

    def __init__(self, env, config: dict) -> None:
        super().__init__(env, config)
        self.k = int(config["max_obstacles"])
        self.memory = blind_memory.BlindZoneMemory(env) if config["memory"] else None
        self.flat = config["obs_layout"] == "flat"

    def dict_space(self) -> spaces.Dict:
        """The Dict space of the parts, whatever the layout."""
        space = feature_space(self.k)
        if self.memory is not None:
            space = spaces.Dict({**space.spaces, "memory": blind_memory.space()})
        return space

    def space(self) -> spaces.Dict | spaces.Box:
        space = self.dict_space()
        return flat_space(space) if self.flat else space

    def reset(self, seed: int) -> None:
        if self.memory is not None:
            self.memory.reset()

    def obstacles(self, state, machine_velocity: np.ndarray) -> np.ndarray:
        """(K, 11) obstacle rows for the machine's ``state`` (``MachineState``) and its
        velocity (2,) m/s in the field frame."""
        raise NotImplementedError

    def observe(self, status) -> dict:
        self.tracks, self.frame_truth, self.frame = [], None, None
        env = self.env
        st = env.world.machine.state
        obstacles = self.obstacles(st, env.machine_velocity())
        progress = env.progress_m() / self.config["goal_distance"]
        obs = {"obstacles": obstacles,
               "machine": machine_features(st.speed, status.cross_track, progress)}
        if self.memory is not None:
            obs["memory"] = self.memory.update(obs)
        return flatten(obs) if self.flat else obs


class GroundTruthObservation(FeatureObservation):
    """Every actor of the simulator, from its state (no rendering)."""

    name = "ground_truth"

    def reset(self, seed: int) -> None:
        super().reset(seed)
        world = self.env.world
        self._features = GroundTruthFeatures(self.k, world.camera_cfg, world.actors)

    def obstacles(self, state, machine_velocity: np.ndarray) -> np.ndarray:
        return self._features(self.env.world, machine_velocity)


class TracksObservation(FeatureObservation):
    """Deep SORT's confirmed tracks on the rendered frame (``env.perception_settings``:
    the checked pipeline settings); ``pipeline`` is the episode's perception pipeline."""

    name = "tracks"
    renders = True

    def __init__(self, env, config: dict) -> None:
        super().__init__(env, config)
        self.settings = env.perception_settings
        self.pipeline = None
        self._features = TrackFeatures(self.k, env.dt)

    def reset(self, seed: int) -> None:
        from paddysim.loop.pipeline import PerceptionPipeline

        super().reset(seed)
        self.pipeline = PerceptionPipeline(self.settings, seed)
        self._features.reset()

    def obstacles(self, state, machine_velocity: np.ndarray) -> np.ndarray:
        from paddysim.sensors import groundtruth

        world = self.env.world
        frame = self.frame = world.render()
        gts = groundtruth.compute(frame, world.actors, world.uid_to_actor)
        result = self.pipeline(frame, gts)
        self.tracks, self.frame_truth = list(result.tracks), gts
        h, w = frame.rgb.shape[:2]
        return self._features(result.tracks, state.xy, state.yaw, machine_velocity, w, h)


class PemObservation(FeatureObservation):
    """Tracks sampled from the perception error model ``env.pem_file`` (None = the
    shipped one), drawn from the episode seed's ``pem`` stream."""

    name = "pem"

    def __init__(self, env, config: dict) -> None:
        from paddysim.pem.model import PerceptionErrorModel

        super().__init__(env, config)
        self.model = PerceptionErrorModel.load(env.pem_file)
        self._sampler = None
        self._features = TrackFeatures(self.k, env.dt)

    def reset(self, seed: int) -> None:
        from paddysim.pem.sampler import PemTracks
        from paddysim.util.rng import stream

        super().reset(seed)
        self._sampler = PemTracks(self.model, self.env.world.camera_cfg, self.env.dt,
                                  stream(seed, "pem"))
        self._features.reset()

    def obstacles(self, state, machine_velocity: np.ndarray) -> np.ndarray:
        world = self.env.world
        tracks = self.tracks = self._sampler(world)
        cam = world.camera_cfg
        return self._features(tracks, state.xy, state.yaw, machine_velocity, cam.width,
                              cam.height)


class ImageObservation(ObservationType):
    """The camera frame (H, W, 3) uint8, rendered at ``image_size = [W, H]``."""

    name = "image"
    renders = True

    def __init__(self, env, config: dict) -> None:
        super().__init__(env, config)
        for key, asked in (("memory", config["memory"]),
                           ("obs_layout: flat", config["obs_layout"] == "flat")):
            if asked:
                *most, last = [n for n, c in OBSERVATIONS.items()
                               if issubclass(c, FeatureObservation)]
                raise InputError(f"PaddyAvoid config: {key} needs a feature observation "
                                 f"({', '.join(most)} or {last}), not obs='image'")

    @staticmethod
    def camera_size(config: dict) -> tuple[int, int] | None:
        return tuple(config["image_size"])

    def space(self) -> spaces.Box:
        cam = self.env.scenario.data["camera"]
        return image_space(cam["width"], cam["height"])

    def observe(self, status) -> np.ndarray:
        self.frame = self.env.world.render()
        return self.frame.rgb


OBSERVATIONS: dict[str, type[ObservationType]] = {
    GroundTruthObservation.name: GroundTruthObservation,
    TracksObservation.name: TracksObservation,
    ImageObservation.name: ImageObservation,
    PemObservation.name: PemObservation,
}


def observation_class(mode: str) -> type[ObservationType]:
    """The registered class of observation mode ``mode``; InputError naming the known
    ones."""
    return registered(OBSERVATIONS, "obs", mode)


def observation_factory(env, config: dict) -> ObservationType:
    """The observation type of ``config["obs"]`` for ``env``."""
    return observation_class(config["obs"])(env, config)
