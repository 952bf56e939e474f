"""Image-space randomisation of a rendered frame: exposure (sun intensity x frame
exposure), gamma, white balance, motion blur, sensor noise, and JPEG compression.

None of these move an object, so the ground-truth boxes stay valid. Every draw comes
from the generator passed in (one per image), so the bytes out depend only on the seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

IMAGE_RANGES: dict[str, object] = {
    "exposure": [0.85, 1.15],
    "gamma": [0.8, 1.25],
    "white_balance_gain": [0.94, 1.06],
    "motion_blur_probability": 0.25,
    "motion_blur_px": [3, 9],
    "noise_probability": 0.7,
    "noise_sigma": [1.0, 6.0],
    "jpeg_quality": [60, 95],
}


@dataclass(frozen=True)
class ImageLook:
    """One image's effects: brightness gain, gamma, per-channel (RGB) gains, blur
    kernel length (px, 0 = none) and angle (deg), noise sigma (8-bit levels), JPEG
    quality (0–100)."""

    brightness: float
    gamma: float
    channel_gain: tuple[float, float, float]
    blur_px: int
    blur_angle_deg: float
    noise_sigma: float
    jpeg_quality: int


def draw_look(rng: np.random.Generator, sun_intensity: float) -> ImageLook:
    """Draw one image's effects; ``sun_intensity`` is the episode's brightness factor."""
    r = IMAGE_RANGES
    blur = int(rng.integers(r["motion_blur_px"][0], r["motion_blur_px"][1] + 1)) \
        if rng.random() < r["motion_blur_probability"] else 0  # type: ignore[index,operator]
    angle = float(rng.uniform(-25, 25) + (90 if rng.random() < 0.3 else 0))
    noise = float(rng.uniform(*r["noise_sigma"])) \
        if rng.random() < r["noise_probability"] else 0.0  # type: ignore[misc,operator]
    gains = rng.uniform(*r["white_balance_gain"], 3)  # type: ignore[misc]
    return ImageLook(
        brightness=sun_intensity * float(rng.uniform(*r["exposure"])),  # type: ignore[misc]
        gamma=float(rng.uniform(*r["gamma"])),  # type: ignore[misc]
        channel_gain=(float(gains[0]), float(gains[1]), float(gains[2])),
        blur_px=blur, blur_angle_deg=angle, noise_sigma=noise,
        jpeg_quality=int(rng.integers(r["jpeg_quality"][0], r["jpeg_quality"][1] + 1)),
    )  # type: ignore[index]


def _tone_luts(look: ImageLook) -> np.ndarray:
    """(256, 1, 3) uint8 lookup: gain, then gamma, per channel."""
    x = np.arange(256, dtype=np.float64) / 255.0
    out = [np.clip(look.brightness * g * x, 0, 1) ** look.gamma for g in look.channel_gain]
    return np.round(np.stack(out, axis=1) * 255).astype(np.uint8)[:, None, :]


def _blur_kernel(length: int, angle_deg: float) -> np.ndarray:
    """A normalised line kernel (length, length) float32 at ``angle_deg``."""
    k = np.zeros((length, length), np.float32)
    c = (length - 1) / 2
    t = np.linspace(-c, c, 4 * length)
    a = np.radians(angle_deg)
    xs = np.clip(np.round(c + t * np.cos(a)).astype(int), 0, length - 1)
    ys = np.clip(np.round(c - t * np.sin(a)).astype(int), 0, length - 1)
    k[ys, xs] = 1.0
    return k / k.sum()


def apply_look(rgb: np.ndarray, look: ImageLook, rng: np.random.Generator) -> np.ndarray:
    """Apply ``look`` to an (H, W, 3) uint8 RGB image; returns a new uint8 image."""
    out = cv2.LUT(np.ascontiguousarray(rgb), _tone_luts(look))
    if look.blur_px:
        out = cv2.filter2D(out, -1, _blur_kernel(look.blur_px, look.blur_angle_deg),
                           borderType=cv2.BORDER_REFLECT)
    if look.noise_sigma > 0:
        noise = rng.standard_normal(out.shape, dtype=np.float32) * look.noise_sigma
        out = np.clip(out.astype(np.float32) + noise, 0, 255).astype(np.uint8)
    return out


def encode_jpeg(rgb: np.ndarray, quality: int) -> bytes:
    """(H, W, 3) RGB uint8 → JPEG bytes at ``quality`` (deterministic)."""
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    return buf.tobytes()
