"""The transplanter's camera: intrinsics, mounting, EGL rendering and image effects.

Conventions: camera axes as OpenCV (x right, y down, z forward); pixel coordinates are
continuous with (0, 0) at the top-left corner of the top-left pixel, so a pixel (col, row)
covers [col, col + 1) x [row, row + 1). ``K`` maps camera coordinates to pixels:
u = fx X / Z + cx, v = fy Y / Z + cy.

One ``getCameraImage`` call per frame gives colour, depth and the segmentation mask;
sky, the water's sky reflection (Fresnel-like, by image row) and ripples (a remap of the
water pixels) are applied in image space afterwards, so they cost no extra render; so are
a scenario's conditions (light, shadows, glare, haze, exposure:
:mod:`paddysim.sensors.conditions`).

The mask costs the EGL plugin a second pass (``paddysim bench sim`` prices it, ``layers``)
but cannot be rebuilt from the colour pass's depth: that buffer is 16-bit (steps of
1/65536 of the 0..1 range: 1.5 cm at 10 m, 6 cm at 20 m, 38 cm at 50 m), so a shin
among seedling blades at those ranges cannot be told from the blades in front of it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from paddysim.scenario.schema import CAMERA
from paddysim.sensors.condition_effects import ConditionEffects, ShadowCaster
from paddysim.sensors.conditions import Conditions
from paddysim.world.bullet import p, quiet_native_stdout
from paddysim.world.frustum import Frustum

NEAR, FAR = 0.1, 300.0
_CAMERA = CAMERA.settings
# ripple remap maps by (height, width, row scale, amplitude, phase key), oldest dropped
_RIPPLE_MAPS: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
_RIPPLE_CACHE_SIZE = 48


@dataclass
class CameraConfig:
    """Mounting and optics. Defaults: a DFK-23U445 with a 4 mm lens on the crossbar (the
    scenario schema's camera block, :data:`paddysim.scenario.schema.CAMERA`, declares
    them; ``mount_forward`` is the machine's, not a scenario setting)."""

    width: int = _CAMERA["width"].default
    height: int = _CAMERA["height"].default
    hfov_deg: float = _CAMERA["hfov_deg"].default
    mount_height: float = _CAMERA["mount_height"].default  # m above the water
    pitch_deg: float = _CAMERA["pitch_deg"].default  # downwards
    mount_forward: float = 1.72  # m ahead of the rear axle
    rate: float = _CAMERA["rate"].default  # Hz

    def intrinsics(self) -> np.ndarray:
        """K (3, 3) for square pixels and a centred principal point."""
        fx = (self.width / 2) / np.tan(np.radians(self.hfov_deg) / 2)
        return np.array([[fx, 0.0, self.width / 2], [0.0, fx, self.height / 2], [0, 0, 1.0]])

    def mount_rotation(self) -> np.ndarray:
        """machine_from_camera rotation (3, 3): columns are the camera's x, y, z axes."""
        pitch = np.radians(self.pitch_deg)
        forward = np.array([np.cos(pitch), 0.0, -np.sin(pitch)])
        right = np.array([0.0, -1.0, 0.0])
        return np.stack([right, np.cross(forward, right), forward], axis=1)


@dataclass
class Frame:
    """One rendered frame: ``rgb`` (H, W, 3) uint8, ``seg`` (H, W) int32 object ids (-1 =
    sky), raw depth buffer (H, W) float32 in 0..1, ``K`` (3, 3), ``world_from_camera``
    (4, 4), ``index`` from 0 and time ``t`` (s)."""

    index: int
    t: float
    rgb: np.ndarray
    seg: np.ndarray
    depth_buffer: np.ndarray
    K: np.ndarray
    world_from_camera: np.ndarray

    @property
    def depth_m(self) -> np.ndarray:
        """Distance along the optical axis (H, W) in metres."""
        return depth_metres(self.depth_buffer)


def depth_metres(depth_buffer: np.ndarray) -> np.ndarray:
    """The renderer's depth buffer values (any shape, 0..1) → depth along the optical
    axis (m), for the camera's NEAR and FAR planes."""
    return FAR * NEAR / (FAR - (FAR - NEAR) * depth_buffer)


def look_from(world_from_camera: np.ndarray) -> list[float]:
    """PyBullet's column-major OpenGL view matrix for an OpenCV-axes camera pose."""
    gl = world_from_camera.copy()
    gl[:3, 1] *= -1.0
    gl[:3, 2] *= -1.0
    view = np.linalg.inv(gl)
    return view.ravel(order="F").tolist()


def project(K: np.ndarray, world_from_camera: np.ndarray, points: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    """World points (N, 3) → pixels (N, 2) and depth Z (N,) m along the optical axis."""
    rot, t = world_from_camera[:3, :3], world_from_camera[:3, 3]
    cam = (points - t) @ rot
    z = cam[:, 2]
    safe = np.where(np.abs(z) < 1e-6, 1e-6, z)
    uv = (cam[:, :2] / safe[:, None]) * np.diag(K)[:2] + K[:2, 2]
    return uv, z


@dataclass
class ImageEffects:
    """Sky gradient, the water's reflection of the sky and ripples, for one camera."""

    cfg: CameraConfig
    sky_zenith: tuple[float, float, float] = (0.45, 0.62, 0.85)
    sky_horizon: tuple[float, float, float] = (0.82, 0.86, 0.9)
    ripple_px: float = 1.6  # displacement amplitude at the bottom row (px)
    ripples: bool = True

    def __post_init__(self) -> None:
        h, w = self.cfg.height, self.cfg.width
        K = self.cfg.intrinsics()
        rows = np.arange(h) + 0.5
        # elevation of each image row's centre ray (rad), from the pitch and fy
        elev = -np.radians(self.cfg.pitch_deg) + np.arctan((K[1, 2] - rows) / K[1, 1])
        t = np.clip(elev / np.radians(40), 0.0, 1.0)[:, None]
        sky = (1 - t) * np.array(self.sky_horizon) + t * np.array(self.sky_zenith)
        self.sky = np.ascontiguousarray(
            np.broadcast_to((sky * 255)[:, None, :], (h, w, 3)).astype(np.uint8))
        # grazing rays (near the horizon) reflect more of the sky: Schlick-like weight
        depression = np.clip(-elev, 1e-3, None)
        fresnel = 0.02 + 0.5 * (1 - np.sin(depression)) ** 8
        keep = np.broadcast_to((1 - fresnel)[:, None, None], (h, w, 3))
        self.water_keep = np.ascontiguousarray(np.round(keep * 255).astype(np.uint8))
        add = fresnel[:, None] * np.array(self.sky_horizon) * 255
        self.water_add = np.ascontiguousarray(
            np.broadcast_to(add[:, None, :], (h, w, 3)).astype(np.uint8))
        self.row_scale = np.clip((rows - K[1, 2] + 40) / (h / 2), 0, 1).astype(np.float32)
        # what the ripple maps depend on besides the phase: their cache key, made once
        self._maps_key = (h, w, self.row_scale.tobytes(), float(self.ripple_px))

    def _ripple_maps(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        key = int(round(t * 10)) % 24  # a 2.4 s loop keeps the cache small
        # shared by every camera of the process: an episode's new world reuses the maps
        # (about 5 ms each to build) instead of rebuilding its 24
        cache_key = (*self._maps_key, key)
        maps = _RIPPLE_MAPS.get(cache_key)
        if maps is None:
            h, w = self.cfg.height, self.cfg.width
            phase = key / 24 * 2 * np.pi
            yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
            amp = self.ripple_px * self.row_scale[:, None]
            mx = xx + amp * np.sin(0.045 * xx + 0.31 * yy + phase).astype(np.float32)
            my = yy + 0.6 * amp * np.sin(0.027 * xx - 0.23 * yy + 2 * phase).astype(np.float32)
            # fixed-point maps remap several times faster than float ones
            maps = cv2.convertMaps(mx, my, cv2.CV_16SC2)
            if len(_RIPPLE_MAPS) >= _RIPPLE_CACHE_SIZE:
                _RIPPLE_MAPS.pop(next(iter(_RIPPLE_MAPS)))  # the oldest entry
            _RIPPLE_MAPS[cache_key] = maps
        return maps

    def apply(self, rgb: np.ndarray, seg: np.ndarray, water_uid: int, t: float) -> np.ndarray:
        """Composite the sky on background pixels and tint/ripple water pixels; returns
        the new (H, W, 3) uint8 image (vectorised OpenCV calls, a few ms at 640x480)."""
        water = (seg == water_uid).view(np.uint8)
        tinted = cv2.add(cv2.multiply(rgb, self.water_keep, scale=1 / 255), self.water_add)
        if self.ripples:
            m1, m2 = self._ripple_maps(t)
            tinted = cv2.remap(tinted, m1, m2, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
        out = rgb.copy()
        cv2.copyTo(tinted, water, out)
        cv2.copyTo(self.sky, (seg < 0).view(np.uint8), out)
        return out


class Camera:
    """Renders frames from the machine's pose through PyBullet."""

    def __init__(self, client: int, renderer: int, cfg: CameraConfig, water_uid: int,
                 effects: bool = True, ripples: bool = True,
                 light_direction: tuple[float, float, float] = (0.4, 0.3, 1.0),
                 conditions: Conditions | None = None,
                 shadow_casters: Callable[[], Sequence[ShadowCaster]] | None = None) -> None:
        """``conditions`` (None: the render as it is) replace the light direction with
        their sun's and add their image-space effects; ``shadow_casters`` gives the
        bodies whose shadows they draw."""
        self.client, self.renderer, self.cfg = client, renderer, cfg
        self.K = cfg.intrinsics()
        self.water_uid = water_uid
        sky = {} if conditions is None else {
            k: v for k in ("sky_zenith", "sky_horizon")
            if (v := getattr(conditions, k)) is not None}
        self.effects = ImageEffects(cfg, ripples=ripples, **sky) if effects else None
        self.light_direction = list(light_direction if conditions is None
                                    else conditions.sun_direction)
        self.conditions = None if conditions is None else \
            ConditionEffects(conditions, self.K, cfg.width, cfg.height, depth_metres)
        self.shadow_casters = shadow_casters
        vfov = 2 * np.degrees(np.arctan(cfg.height / 2 / self.K[1, 1]))
        self._proj = p.computeProjectionMatrixFOV(vfov, cfg.width / cfg.height, NEAR, FAR)

    def pose(self, machine_xy: np.ndarray, machine_yaw: float) -> np.ndarray:
        """world_from_camera (4, 4) for the machine's pose on the water."""
        c, s = np.cos(machine_yaw), np.sin(machine_yaw)
        rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        pose = np.eye(4)
        pose[:3, :3] = rz @ self.cfg.mount_rotation()
        pose[:3, 3] = [*(np.asarray(machine_xy) + rz[:2, :2] @ [self.cfg.mount_forward, 0.0]),
                       self.cfg.mount_height]
        return pose

    def frustum(self, world_from_camera: np.ndarray) -> Frustum:
        """The view frustum for a camera pose (4, 4), for culling before a render."""
        return Frustum(self.K, self.cfg.width, self.cfg.height, world_from_camera, NEAR, FAR)

    def capture(self, world_from_camera: np.ndarray, segmentation: bool = True
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The renderer's raw output for a pose (4, 4): RGBA (H, W, 4) uint8, the depth
        buffer (H, W) float32 in 0..1 (16-bit on the EGL plugin) and the segmentation
        mask (H, W) int32; without ``segmentation`` the renderer skips the mask's pass
        (the mask is then all -1), which only a benchmark wants."""
        cfg = self.cfg
        flags = p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX if segmentation \
            else p.ER_NO_SEGMENTATION_MASK
        with quiet_native_stdout():  # the EGL plugin prints driver banners now and then
            _, _, rgba, depth, seg = p.getCameraImage(
                cfg.width, cfg.height, look_from(world_from_camera), self._proj,
                renderer=self.renderer, lightDirection=self.light_direction,
                flags=flags, physicsClientId=self.client)
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(cfg.height, cfg.width, 4)
        depth = np.asarray(depth, dtype=np.float32).reshape(cfg.height, cfg.width)
        if not segmentation:
            return rgba, depth, np.full((cfg.height, cfg.width), -1, np.int32)
        return rgba, depth, np.asarray(seg, dtype=np.int32).reshape(cfg.height, cfg.width)

    def render(self, index: int, t: float, world_from_camera: np.ndarray) -> Frame:
        rgba, depth, seg = self.capture(world_from_camera)
        rgb = cv2.cvtColor(rgba, cv2.COLOR_RGBA2RGB)  # ~70x faster than a strided numpy copy
        cond = self.conditions
        if cond is None:
            if self.effects is not None:
                rgb = self.effects.apply(rgb, seg, self.water_uid, t)
            return Frame(index, t, rgb, seg, depth, self.K, world_from_camera)
        rgb = cond.light(rgb, seg, depth, self.water_uid, world_from_camera,
                         self.shadow_casters)
        if self.effects is not None:
            rgb = self.effects.apply(rgb, seg, self.water_uid, t)
        rgb = cond.finish(rgb, seg, depth, self.water_uid, world_from_camera)
        return Frame(index, t, rgb, seg, depth, self.K, world_from_camera)
