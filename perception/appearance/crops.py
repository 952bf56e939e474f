"""Cutting detection boxes out of a frame, for the appearance descriptors."""

from __future__ import annotations

import cv2
import numpy as np


def box_slices(
    shape: tuple[int, ...], boxes_xyxy: np.ndarray, aspect: float | None = None
) -> list[tuple[slice, slice] | None]:
    """Integer pixel windows of boxes clipped to an image.

    Args:
        shape: image shape ``(H, W, ...)``.
        boxes_xyxy: ``(N, 4)`` x1, y1, x2, y2 (px).
        aspect: if given, widen or heighten each box about its centre to width/height =
            ``aspect`` first (as the reference's crop extraction does).

    Returns:
        ``N`` ``(rows, cols)`` slices, ``None`` where nothing of the box is in the image.
    """
    h_img, w_img = shape[0], shape[1]
    b = np.asarray(boxes_xyxy, dtype=np.float64).reshape(-1, 4).copy()
    if aspect is not None:
        cx, w, h = (b[:, 0] + b[:, 2]) / 2, b[:, 2] - b[:, 0], b[:, 3] - b[:, 1]
        new_w = np.maximum(w, aspect * h)
        new_h = np.maximum(h, new_w / aspect)
        cy = (b[:, 1] + b[:, 3]) / 2
        b = np.c_[cx - new_w / 2, cy - new_h / 2, cx + new_w / 2, cy + new_h / 2]
    x1 = np.clip(np.floor(b[:, 0]), 0, w_img).astype(int)
    y1 = np.clip(np.floor(b[:, 1]), 0, h_img).astype(int)
    x2 = np.clip(np.ceil(b[:, 2]), 0, w_img).astype(int)
    y2 = np.clip(np.ceil(b[:, 3]), 0, h_img).astype(int)
    out: list[tuple[slice, slice] | None] = []
    for a, c, e, f in zip(x1.tolist(), y1.tolist(), x2.tolist(), y2.tolist(), strict=True):
        out.append((slice(c, f), slice(a, e)) if e > a and f > c else None)
    return out


def resize_crops(image_rgb: np.ndarray, boxes: np.ndarray, input_hw: tuple[int, int] | list[int],
                 out: np.ndarray | None = None) -> np.ndarray:
    """``(N, H, W, 3)`` uint8 crops of ``boxes`` (N, 4) x1, y1, x2, y2 px in ``image_rgb``
    (H_img, W_img, 3) uint8, widened to the input aspect ratio ``W / H`` of ``input_hw``
    (H, W) px first, as the reference's crop extraction, and resized bilinearly (one
    ``cv2.resize`` per crop, written straight into the batch); a box wholly outside the
    image gives zeros. ``out``: a C-contiguous ``(N, H, W, 3)`` uint8 batch to fill (reused
    between frames), else a new one."""
    h, w = (int(v) for v in input_hw)
    if out is None:
        out = np.zeros((len(boxes), h, w, 3), dtype=np.uint8)
    for i, win in enumerate(box_slices(image_rgb.shape, boxes, aspect=w / h)):
        if win is None:
            out[i] = 0
        else:
            cv2.resize(image_rgb[win], (w, h), dst=out[i], interpolation=cv2.INTER_LINEAR)
    return out
