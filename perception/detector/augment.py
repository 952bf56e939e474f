"""The ``sim`` recipe's image augmentations, on letterboxed ``(H, W, 3)`` uint8 inputs.

Boxes are ``(N, 5)`` float32 rows ``class, x1, y1, x2, y2`` in input pixels. Every draw
comes from the ``rng`` passed in (seeded by the dataset per item and epoch).

* :func:`mosaic` — four images in the quadrants around a random centre, each at a random
  scale (Bochkovskiy et al. 2020): more objects, more small ones, new contexts per step.
* :func:`random_affine` — random scale and translation (no rotation or shear, so a box
  maps to a box exactly).
* :func:`hsv_jitter` — hue, saturation and value gains (one lookup table per channel).
* :func:`hflip` — a mirror image. Vertical flips, which the paper used, are left out: a
  field camera never sees the sky below the water.

A box cut by a crop or the canvas border keeps its visible part (the labels are visible
boxes) when at least ``min_kept`` of its area and 2 px of each side remain; else it is
dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from perception.detector.input_size import as_wh
from perception.detector.letterbox import PAD_VALUE


@dataclass(frozen=True)
class AugmentConfig:
    """Which augmentations run and how strong they are."""

    hflip: float = 0.5              # probability
    vflip: float = 0.0              # probability (the paper's recipe: 0.5)
    mosaic: float = 0.0             # probability per item
    scale: float = 0.0              # ± relative scale of the affine (0: off)
    translate: float = 0.0          # ± fraction of the side
    hsv: tuple[float, float, float] = (0.0, 0.0, 0.0)  # ± hue, saturation, value gains
    min_kept: float = 0.3

    @classmethod
    def paper(cls) -> AugmentConfig:
        return cls(hflip=0.5, vflip=0.5)

    @classmethod
    def sim(cls) -> AugmentConfig:
        return cls(hflip=0.5, mosaic=0.5, scale=0.3, translate=0.1, hsv=(0.015, 0.5, 0.3))


def clip_boxes(boxes: np.ndarray, x0: float, y0: float, x1: float, y1: float,
               min_kept: float) -> np.ndarray:
    """Clip ``(N, 5)`` boxes to a window; drop those that lose too much."""
    if not len(boxes):
        return boxes
    area = (boxes[:, 3] - boxes[:, 1]) * (boxes[:, 4] - boxes[:, 2])
    out = boxes.copy()
    out[:, [1, 3]] = out[:, [1, 3]].clip(x0, x1)
    out[:, [2, 4]] = out[:, [2, 4]].clip(y0, y1)
    w, h = out[:, 3] - out[:, 1], out[:, 4] - out[:, 2]
    keep = (w >= 2) & (h >= 2) & (w * h >= min_kept * np.maximum(area, 1e-6))
    return out[keep]


def hflip(image: np.ndarray, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = image.shape[1]
    out = boxes.copy()
    out[:, [1, 3]] = s - boxes[:, [3, 1]]
    return image[:, ::-1], out


def vflip(image: np.ndarray, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = image.shape[0]
    out = boxes.copy()
    out[:, [2, 4]] = s - boxes[:, [4, 2]]
    return image[::-1], out


def random_affine(image: np.ndarray, boxes: np.ndarray, rng: np.random.Generator,
                  scale: float, translate: float, min_kept: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Scale about the centre by ``1 ± scale`` and shift by ``± translate · side``."""
    h, w = image.shape[:2]
    sc = float(rng.uniform(1.0 - scale, 1.0 + scale))
    tx, ty = (float(v) for v in rng.uniform(-translate, translate, 2) * (w, h))
    ox, oy = (1.0 - sc) * w / 2 + tx, (1.0 - sc) * h / 2 + ty
    matrix = np.array([[sc, 0.0, ox], [0.0, sc, oy]], dtype=np.float32)
    warped = cv2.warpAffine(image, matrix, (w, h), flags=cv2.INTER_LINEAR,
                            borderValue=(PAD_VALUE,) * 3)
    out = boxes.copy()
    out[:, [1, 3]] = boxes[:, [1, 3]] * sc + ox
    out[:, [2, 4]] = boxes[:, [2, 4]] * sc + oy
    return warped, clip_boxes(out, 0, 0, w, h, min_kept)


def hsv_jitter(image: np.ndarray, rng: np.random.Generator,
               gains: tuple[float, float, float]) -> np.ndarray:
    """Multiply hue, saturation and value by ``1 ± gain`` (RGB in, RGB out)."""
    r = rng.uniform(-1.0, 1.0, 3) * np.asarray(gains) + 1.0
    hue, sat, val = cv2.split(cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2HSV))
    x = np.arange(256, dtype=np.float32)
    lut_h = ((x * r[0]) % 180).astype(np.uint8)
    lut_s = np.clip(x * r[1], 0, 255).astype(np.uint8)
    lut_v = np.clip(x * r[2], 0, 255).astype(np.uint8)
    hsv = cv2.merge((cv2.LUT(hue, lut_h), cv2.LUT(sat, lut_s), cv2.LUT(val, lut_v)))
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)


def mosaic(images: list[np.ndarray], boxes: list[np.ndarray], size: int | tuple[int, int],
           rng: np.random.Generator, min_kept: float) -> tuple[np.ndarray, np.ndarray]:
    """Four original-size images (``(h, w, 3)``, boxes in their pixels) → one input of
    ``size`` (a square's side or ``(W, H)``).

    Image k fills the quadrant k (0 top-left, 1 top-right, 2 bottom-left, 3 bottom-right)
    around a centre drawn in the middle 40 % of the canvas, touching the centre with its
    inner corner; each is first scaled to a random 50–100 % of the letterbox scale.
    """
    cw, ch = as_wh(size)
    canvas = np.full((ch, cw, 3), PAD_VALUE, dtype=np.uint8)
    xc, yc = (int(v) for v in rng.uniform((0.3 * cw, 0.3 * ch), (0.7 * cw, 0.7 * ch)))
    out = []
    for k, (image, bx) in enumerate(zip(images, boxes, strict=True)):
        h, w = image.shape[:2]
        r = min(cw / w, ch / h) * float(rng.uniform(0.5, 1.0))
        nw, nh = max(1, int(round(w * r))), max(1, int(round(h * r)))
        resized = cv2.resize(image, (nw, nh), interpolation=cv2.INTER_LINEAR)
        # where the resized image's top-left corner lands on the canvas
        left = xc - nw if k in (0, 2) else xc
        top = yc - nh if k in (0, 1) else yc
        qx0, qx1 = (0, xc) if k in (0, 2) else (xc, cw)
        qy0, qy1 = (0, yc) if k in (0, 1) else (yc, ch)
        x0, x1 = max(qx0, left), min(qx1, left + nw)
        y0, y1 = max(qy0, top), min(qy1, top + nh)
        if x1 <= x0 or y1 <= y0:
            continue
        canvas[y0:y1, x0:x1] = resized[y0 - top:y1 - top, x0 - left:x1 - left]
        moved = bx.copy()
        moved[:, 1:] *= r
        moved[:, [1, 3]] += left
        moved[:, [2, 4]] += top
        out.append(clip_boxes(moved, x0, y0, x1, y1, min_kept))
    merged = np.concatenate(out) if out else np.zeros((0, 5), dtype=np.float32)
    return canvas, merged.astype(np.float32)
