"""Scene conditions in image space (:class:`~paddysim.sensors.conditions.Conditions`
applied to a rendered frame): light colour and intensity, projected shadows on the
water, the sun's glare on the water, haze by distance, camera exposure.

Why image space: PyBullet's EGL renderer honours only ``lightDirection`` of
``getCameraImage`` (``lightColor`` and the ambient / diffuse / specular coefficients
leave its images unchanged, byte for byte), and its shadow pass is switched off for
speed (``paddysim.world.egl_shadow``). So each condition is applied to the rendered
frame with the frame's own buffers (segmentation, depth) and the camera's projection:

1. :meth:`ConditionEffects.light` — on the raw render, before the sky is composited:
   every pixel times ``light_color x light_intensity`` (per channel), then the pixels of
   the water and of low surfaces inside the bodies' shadows (cast along the sun onto
   z = 0, see :func:`shadow_mask`) times ``ambient`` (the share of light that is not
   direct sunlight).
2. the camera's :class:`~paddysim.sensors.camera.ImageEffects` (sky gradient in the
   condition's sky colours, the water's sky reflection, ripples).
3. :meth:`ConditionEffects.finish` — the sun's glare on the water (a lobe about the
   mirror direction of the sun), haze (a blend toward the haze colour by the range
   along each pixel's ray), then exposure (gain, contrast, gamma: one lookup table),
   saturation and sensor noise (drawn from the scenario's seeded stream ``conditions``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Protocol

import cv2
import numpy as np

from paddysim.sensors.conditions import Conditions
from paddysim.util.rng import stream

#: m: shadow polygons are clipped to points at least this far ahead of the camera (the
#: nearest water the camera can see lies metres ahead, so the clip never shows)
SHADOW_NEAR = 0.5
#: m: surfaces lower than this (seedlings, bunds' feet, mud under the water) take shadows
RECEIVER_HEIGHT = 0.4
#: the lowest sun a shadow is cast from (rad of elevation): shadows grow as 1 / tan
MIN_SUN_ELEVATION = math.radians(1.0)


class ShadowCaster(Protocol):
    """What casts a shadow: a body whose ``surface_points()`` gives world points (K, 3)
    and each point's part index (K,), and whose parts' PyBullet ``uids`` its pixels in
    the segmentation mask carry (:class:`paddysim.world.body.KinematicBody`)."""

    uids: list[int]

    def surface_points(self) -> tuple[np.ndarray, np.ndarray]: ...


def shadow_points(points: np.ndarray, sun: np.ndarray) -> np.ndarray:
    """World points (K, 3) → their shadows on the water z = 0 (K, 3), cast along the unit
    vector ``sun`` (3,) toward the sun; points under the water stay where they are."""
    sz = max(float(sun[2]), math.sin(MIN_SUN_ELEVATION))
    height = np.maximum(points[:, 2], 0.0)
    out = points - (height / sz)[:, None] * sun[None, :]
    out[:, 2] = 0.0
    return out


def _clip_near(poly: np.ndarray) -> np.ndarray:
    """A convex polygon (N, 3) in camera coordinates clipped to z >= SHADOW_NEAR."""
    out = []
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        ina, inb = a[2] >= SHADOW_NEAR, b[2] >= SHADOW_NEAR
        if ina:
            out.append(a)
        if ina != inb:
            f = (SHADOW_NEAR - a[2]) / (b[2] - a[2])
            out.append(a + f * (b - a))
    return np.array(out).reshape(-1, 3)


def shadow_mask(points: np.ndarray, part: np.ndarray, sun: np.ndarray, K: np.ndarray,
                world_from_camera: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Where the parts' shadows fall in the image: (H, W) uint8, 1 inside.

    ``points`` (N, 3) world surface points, ``part`` (N,) the part each belongs to
    (each part's shadow is the convex hull of its points' shadows, exact for the convex
    parts bodies are made of), ``sun`` (3,) unit vector toward the sun, ``K`` (3, 3),
    ``world_from_camera`` (4, 4), ``shape`` (H, W). Pixel (col, row) covers
    [col, col + 1) x [row, row + 1), as in :mod:`paddysim.sensors.camera`; a pixel is
    inside when its centre is, or OpenCV's outline of the polygon touches it (so a shadow
    may reach half a pixel beyond its exact footprint)."""
    h, w = shape
    mask = np.zeros((h, w), np.uint8)
    if not len(points):
        return mask
    order = np.argsort(part, kind="stable")
    ground = shadow_points(points[order], sun)
    rot, t = world_from_camera[:3, :3], world_from_camera[:3, 3]
    cam = (ground - t) @ rot
    starts = np.flatnonzero(np.r_[True, np.diff(part[order]) != 0])
    ends = np.r_[starts[1:], len(order)]
    z = cam[:, 2]
    z_lo, z_hi = np.minimum.reduceat(z, starts), np.maximum.reduceat(z, starts)
    f, c = np.diag(K)[:2], K[:2, 2]
    uv = cam[:, :2] / np.maximum(z, SHADOW_NEAR)[:, None] * f + c
    lo, hi = np.minimum.reduceat(uv, starts), np.maximum.reduceat(uv, starts)
    in_front = z_lo >= SHADOW_NEAR
    off_image = (hi[:, 0] < 0) | (hi[:, 1] < 0) | (lo[:, 0] > w) | (lo[:, 1] > h)
    # OpenCV fills about pixel centres; 4 fractional bits
    fixed = _fixed(uv)
    for k in np.flatnonzero((z_hi >= SHADOW_NEAR) & ~(in_front & off_image)).tolist():
        s0, s1 = starts[k], ends[k]
        if in_front[k]:
            pts = fixed[s0:s1]
        else:  # partly behind the near plane: the hull on the water plane, clipped
            hull = cv2.convexHull(ground[s0:s1, :2].astype(np.float32)).reshape(-1, 2)
            poly = _clip_near((np.column_stack([hull, np.zeros(len(hull))]) - t) @ rot)
            if len(poly) < 3:
                continue
            pts = _fixed(poly[:, :2] / poly[:, 2:3] * f + c)
        cv2.fillConvexPoly(mask, cv2.convexHull(pts), 1, lineType=cv2.LINE_8, shift=4)
    return mask


def _fixed(uv: np.ndarray) -> np.ndarray:
    """Pixel coordinates (N, 2) → OpenCV's 4-bit fixed point about pixel centres."""
    return np.clip(np.round((uv - 0.5) * 16), -2**26, 2**26).astype(np.int32)


def _rays(K: np.ndarray, width: int, height: int, step: int = 1) -> np.ndarray:
    """The viewing rays (x/z, y/z, 1) in camera coordinates of the centres of
    ``step`` x ``step`` pixel blocks, (H / step, W / step, 3) float32: a ray's point at
    1 m of depth along the optical axis."""
    u = (np.arange(0, width, step) + step / 2 - K[0, 2]) / K[0, 0]
    v = (np.arange(0, height, step) + step / 2 - K[1, 2]) / K[1, 1]
    rays = np.empty((len(v), len(u), 3), np.float32)
    rays[..., 0] = u[None, :]
    rays[..., 1] = v[:, None]
    rays[..., 2] = 1.0
    return rays


def tone_lut(gain: float, contrast: float, gamma: float) -> np.ndarray:
    """(256,) uint8: x (0..1) → clip(0.5 + contrast (gain x - 0.5)) ** gamma."""
    x = np.arange(256, dtype=np.float64) / 255.0
    y = np.clip(0.5 + contrast * (gain * x - 0.5), 0.0, 1.0) ** gamma
    return np.round(y * 255).astype(np.uint8)


def saturation_matrix(saturation: float) -> np.ndarray:
    """(3, 3) float32 RGB → RGB: each channel s x + (1 - s) luma (Rec. 601 weights)."""
    luma = np.array([0.299, 0.587, 0.114])
    return (saturation * np.eye(3) + (1 - saturation) * np.ones((3, 1)) * luma).astype(
        np.float32)


#: the glare lobe is smooth: it is computed on blocks of this many pixels a side
GLARE_STEP = 4
#: noise frames are windows into a bank of this many frames' worth of normal draws
NOISE_BANK = 2


class ConditionEffects:
    """The image-space conditions of one camera (``K`` (3, 3), ``width`` x ``height``);
    ``depth_of`` turns the renderer's depth buffer (any shape, 0..1) into depth along
    the optical axis (m).

    Water pixels carry no depth (the water plane is drawn without depth writes, so the
    buffer holds the far plane there): their range and their height (z = 0) come from
    each pixel's ray meeting the water plane instead."""

    def __init__(self, cond: Conditions, K: np.ndarray, width: int, height: int,
                 depth_of: Callable[[np.ndarray], np.ndarray]) -> None:
        self.cond, self.shape, self.K = cond, (height, width), np.asarray(K, float)
        self.depth_of = depth_of
        self.sun = np.asarray(cond.sun_direction, float)
        self.rng = stream(cond.seed, "conditions")
        x = np.arange(256, dtype=np.float64)
        gains = np.asarray(cond.light_color) * cond.light_intensity
        self._light_lut = np.clip(np.round(x[:, None] * gains[None, :]), 0, 255).astype(
            np.uint8)[:, None, :]  # (256, 1, 3)
        self._tone = tone_lut(cond.gain, cond.contrast, cond.gamma)
        self._saturation = saturation_matrix(cond.saturation)
        self._rays = _rays(self.K, width, height)  # depth 1 m
        self._length = np.linalg.norm(self._rays, axis=2)  # range (m) per m of depth
        self._water_depth: tuple[bytes, tuple[np.ndarray, np.ndarray]] | None = None
        self._haze = np.ascontiguousarray(np.broadcast_to(
            np.asarray(cond.haze_color, np.float32) * 255, (height, width, 3)).astype(np.uint8))
        coarse = _rays(self.K, width, height, GLARE_STEP)
        self._coarse_dirs = coarse / np.linalg.norm(coarse, axis=2, keepdims=True)
        spread = math.radians(cond.glare_spread_deg)
        # a rippled surface spreads the sun's image in elevation; across, a low sun's
        # glint narrows to a path (a cross tilt of the waves barely turns a grazing ray)
        self._glare_sigma = (spread, spread * (0.3 + 0.7 * max(float(self.sun[2]), 0.0)))
        self._glare_rgb = np.asarray(cond.light_color, np.float32) * cond.glare * 255
        self._caster_lut: np.ndarray | None = None
        self._noise = None
        if cond.noise > 0:  # drawn once, seeded; each frame a random window of it
            size = height * width * 3
            self._noise = self.rng.standard_normal(size * NOISE_BANK, dtype=np.float32)
            self._noise *= np.float32(cond.noise)

    # --- geometry of a frame ------------------------------------------------------------
    def _vertical(self, world_from_camera: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each pixel's ray's world z per m of depth (H, W), and the depth (H, W) m at
        which it meets z = 0 (inf for rays that do not go down), both float32. They
        depend only on the camera's height and tilt, so they are kept until those change
        (every frame with camera jitter, never without)."""
        key = world_from_camera[2].tobytes()
        if self._water_depth is None or self._water_depth[0] != key:
            rz = self._rays @ world_from_camera[2, :3].astype(np.float32)
            with np.errstate(divide="ignore"):
                depth = np.where(rz < 0, -np.float32(world_from_camera[2, 3]) / rz,
                                 np.float32(np.inf)).astype(np.float32)
            self._water_depth = (key, (rz, depth))
        return self._water_depth[1]

    def water_depth(self, world_from_camera: np.ndarray) -> np.ndarray:
        """Depth along the optical axis (H, W) float32 m at which each pixel's ray meets
        the water plane z = 0 (inf above the horizon)."""
        return self._vertical(world_from_camera)[1]

    # --- before the sky ---------------------------------------------------------------
    def light(self, rgb: np.ndarray, seg: np.ndarray, depth_buffer: np.ndarray,
              water_uid: int, world_from_camera: np.ndarray,
              casters: Callable[[], Sequence[ShadowCaster]] | None = None) -> np.ndarray:
        """The light's colour and intensity on the raw render (H, W, 3) uint8, then the
        bodies' shadows on what lies on the water: water pixels (``seg == water_uid``)
        and other surfaces lower than :data:`RECEIVER_HEIGHT` m (seedlings, mud) that are
        no caster's part. Returns a new image or ``rgb`` itself when nothing applies."""
        c = self.cond
        if c.lit:
            rgb = cv2.LUT(rgb, self._light_lut)
        if c.shadows and c.ambient < 1.0 and casters is not None and self.sun[2] > 0:
            bodies = casters()
            mask = self.shadows(bodies, world_from_camera)
            x, y, w, h = cv2.boundingRect(mask)
            if w and h:
                box = (slice(y, y + h), slice(x, x + w))
                mask[box] &= self._receivers(seg[box], depth_buffer[box], water_uid, bodies,
                                             world_from_camera, box)
                dark = cv2.multiply(rgb[box], (c.ambient, c.ambient, c.ambient, 0.0))
                rgb = rgb if c.lit else rgb.copy()
                cv2.copyTo(dark, mask[box], rgb[box])
        return rgb

    def _receivers(self, seg: np.ndarray, depth_buffer: np.ndarray, water_uid: int,
                   bodies: Sequence[ShadowCaster], world_from_camera: np.ndarray,
                   box: tuple[slice, slice]) -> np.ndarray:
        """(h, w) uint8 over the image window ``box``: 1 where a shadow cast on the water
        plane shows (water, and low surfaces that are no caster's part)."""
        if self._caster_lut is None:
            uids = [u for b in bodies for u in b.uids]
            self._caster_lut = np.zeros(max(uids, default=0) + 2, bool)
            self._caster_lut[uids] = True
        lut = self._caster_lut
        uid = seg & 0xFFFFFF  # objectUid + ((link + 1) << 24)
        rz = self._vertical(world_from_camera)[0][box]
        z = world_from_camera[2, 3] + self.depth_of(depth_buffer) * rz
        low = (seg >= 0) & ~np.take(lut, uid, mode="clip") & (z < RECEIVER_HEIGHT)
        return (low | (seg == water_uid)).view(np.uint8)

    def shadows(self, bodies: Sequence[ShadowCaster], world_from_camera: np.ndarray
                ) -> np.ndarray:
        """The bodies' shadow mask (H, W) uint8 for a camera pose (4, 4)."""
        pts, parts, offset = [], [], 0
        for body in bodies:
            p, k = body.surface_points()
            pts.append(p)
            parts.append(k + offset)
            offset += int(k.max()) + 1 if len(k) else 0
        if not pts:
            return np.zeros(self.shape, np.uint8)
        return shadow_mask(np.concatenate(pts), np.concatenate(parts), self.sun, self.K,
                           world_from_camera, self.shape)

    # --- after the sky ----------------------------------------------------------------
    def finish(self, rgb: np.ndarray, seg: np.ndarray, depth_buffer: np.ndarray,
               water_uid: int, world_from_camera: np.ndarray) -> np.ndarray:
        """Glare on the water, haze by range, exposure, saturation, noise on the final
        (H, W, 3) uint8 image (``depth_buffer`` (H, W) the renderer's, 0..1). Returns a
        new image or ``rgb`` itself when nothing applies."""
        c = self.cond
        water = None
        if c.glare > 0 and self.sun[2] > 0:  # a sun below the horizon neither glints
            water = seg == water_uid
            rgb = self._glare(rgb, water.view(np.uint8), world_from_camera)
        if c.haze_density > 0:
            water = seg == water_uid if water is None else water
            depth = self.depth_of(depth_buffer)
            cv2.copyTo(self.water_depth(world_from_camera), water.view(np.uint8), depth)
            keep = cv2.exp(depth * (self._length * np.float32(-c.haze_density)))
            rgb = cv2.blendLinear(rgb, self._haze, keep, 1.0 - keep)
        if c.toned:
            rgb = cv2.LUT(rgb, self._tone)
        if c.saturation != 1.0:
            rgb = cv2.transform(rgb, self._saturation)
        if self._noise is not None:
            n = rgb.size
            start = int(self.rng.integers(0, len(self._noise) - n + 1))
            rgb = cv2.add(rgb, self._noise[start:start + n].reshape(rgb.shape),
                          dtype=cv2.CV_8U)
        return rgb

    def _coarse_lobe(self, world_from_camera: np.ndarray) -> np.ndarray:
        """The glare lobe at the centres of :data:`GLARE_STEP`-pixel blocks (h, w)."""
        d = self._coarse_dirs @ world_from_camera[:3, :3].T  # unit view rays, world
        sx, sy, sz = (float(v) for v in self.sun)
        sun_el = math.asin(min(max(sz, -1.0), 1.0))
        up = np.arcsin(np.clip(-d[..., 2], -1.0, 1.0)) - sun_el  # mirrored: z is -d_z
        turn = np.arctan2(d[..., 0] * sy - d[..., 1] * sx, d[..., 0] * sx + d[..., 1] * sy)
        sv, sh = self._glare_sigma
        across = turn * (math.cos(sun_el) / sh)  # the azimuth gap as an angle on the sky
        return cv2.exp((-(up / sv) ** 2 - across ** 2).astype(np.float32))

    def glare_lobe(self, world_from_camera: np.ndarray) -> np.ndarray:
        """The sun's reflection weight (H, W) float32 in 0..1: each pixel's viewing ray
        mirrored in the water against the sun, exp(-(de / sv)^2 - (da cos e / sh)^2) with
        de, da the gaps in elevation and azimuth (rad), e the sun's elevation, sv the
        spread and sh narrower for a low sun: a glitter path. Computed on
        :data:`GLARE_STEP`-pixel blocks and interpolated (it is smooth)."""
        return self._upsample(self._coarse_lobe(world_from_camera)[..., None],
                              (0, 0))[..., 0]

    def _upsample(self, coarse: np.ndarray, at: tuple[int, int]) -> np.ndarray:
        """Coarse blocks (h, w, C) whose first block is block ``at`` (row, col) → pixels,
        clipped to the image. Resize's half-pixel rule puts coarse pixel i at
        step i + step / 2: its block's centre."""
        ch, cw = coarse.shape[:2]
        full = cv2.resize(coarse, (cw * GLARE_STEP, ch * GLARE_STEP),
                          interpolation=cv2.INTER_LINEAR).reshape(ch * GLARE_STEP,
                                                                  cw * GLARE_STEP, -1)
        h, w = self.shape
        return full[:h - at[0] * GLARE_STEP, :w - at[1] * GLARE_STEP]

    def _glare(self, rgb: np.ndarray, water: np.ndarray, world_from_camera: np.ndarray
               ) -> np.ndarray:
        """Add the glare layer to the water pixels, only over the blocks (and one block
        around them) where it adds at least half a level."""
        coarse = self._coarse_lobe(world_from_camera)
        rows, cols = np.nonzero(coarse * float(self._glare_rgb.max()) >= 0.5)
        if not len(rows):
            return rgb
        r0, c0 = max(rows.min() - 1, 0), max(cols.min() - 1, 0)
        r1, c1 = rows.max() + 2, cols.max() + 2
        layer = self._upsample(coarse[r0:r1, c0:c1, None] * self._glare_rgb, (r0, c0))
        box = (slice(r0 * GLARE_STEP, r0 * GLARE_STEP + layer.shape[0]),
               slice(c0 * GLARE_STEP, c0 * GLARE_STEP + layer.shape[1]))
        out = rgb.copy()
        cv2.add(rgb[box], layer, dst=out[box], mask=water[box], dtype=cv2.CV_8U)
        return out
