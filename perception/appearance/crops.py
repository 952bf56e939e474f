"""Cutting detection boxes out of a frame, for the appearance descriptors."""

from __future__ import annotations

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
