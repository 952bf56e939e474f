"""Letterbox resizing: fit an image into the network input keeping its aspect ratio.

The input is ``S × S`` or ``W × H`` (input_size.py). The image is scaled by
``r = min(H / h, W / w)``, centred and padded with grey (114).
:func:`unletterbox_boxes` maps boxes from network-input pixels back to original pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from perception.detector.input_size import as_wh

PAD_VALUE = 114


@dataclass(frozen=True)
class LetterboxInfo:
    """How an image was placed: scale factor and left/top padding in input pixels."""

    scale: float
    pad_x: float
    pad_y: float
    width: int
    height: int


def letterbox(image: np.ndarray, size: int | tuple[int, int]) -> tuple[np.ndarray, LetterboxInfo]:
    """``(h, w, 3)`` uint8 → ``(H, W, 3)`` uint8 plus the placement; ``size`` is a square's
    side or ``(W, H)``.

    Raises:
        ValueError: if ``image`` is not an ``(H, W, 3)`` array with H, W > 0.
    """
    if image.ndim != 3 or image.shape[2] != 3 or image.shape[0] == 0 or image.shape[1] == 0:
        raise ValueError(f"expected an (H, W, 3) RGB image, got shape {image.shape}")
    out_w, out_h = as_wh(size)
    h, w = image.shape[:2]
    r = min(out_h / h, out_w / w)
    nw, nh = max(1, int(round(w * r))), max(1, int(round(h * r)))
    resized = image if (nw, nh) == (w, h) else cv2.resize(image, (nw, nh), interpolation=cv2.INTER_LINEAR)
    px, py = (out_w - nw) // 2, (out_h - nh) // 2
    out = np.full((out_h, out_w, 3), PAD_VALUE, dtype=np.uint8)
    out[py : py + nh, px : px + nw] = resized
    return out, LetterboxInfo(r, float(px), float(py), w, h)


def letterbox_boxes(boxes: np.ndarray, info: LetterboxInfo) -> np.ndarray:
    """``(N, 4)`` boxes ``x1, y1, x2, y2`` in original pixels → network-input pixels."""
    out = boxes.astype(np.float32) * info.scale
    out[:, [0, 2]] += info.pad_x
    out[:, [1, 3]] += info.pad_y
    return out


def unletterbox_boxes(boxes: np.ndarray, info: LetterboxInfo) -> np.ndarray:
    """``(N, 4)`` boxes in network-input pixels → original pixels, clipped to the image."""
    out = boxes.astype(np.float32).copy()
    out[:, [0, 2]] = (out[:, [0, 2]] - info.pad_x) / info.scale
    out[:, [1, 3]] = (out[:, [1, 3]] - info.pad_y) / info.scale
    out[:, [0, 2]] = out[:, [0, 2]].clip(0, info.width)
    out[:, [1, 3]] = out[:, [1, 3]].clip(0, info.height)
    return out


def to_tensor_batch(images: list[np.ndarray]) -> np.ndarray:
    """List of ``(H, W, 3)`` uint8 → ``(B, 3, H, W)`` float32 in [0, 1]."""
    batch = np.stack(images).astype(np.float32) / 255.0
    return np.ascontiguousarray(batch.transpose(0, 3, 1, 2))
