"""Small builders shared by the tracking tests."""

from __future__ import annotations

import numpy as np


def box(cx: float, cy: float, w: float = 40.0, h: float = 100.0) -> list[float]:
    """x1, y1, x2, y2 of a box centred at (cx, cy)."""
    return [cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2]


def frame(boxes: list[list[float]], feats: list[np.ndarray], scores: list[float] | None = None):
    """Arguments of ``Tracker.update`` for one frame."""
    n = len(boxes)
    return (
        np.array(boxes, dtype=np.float64).reshape(n, 4),
        np.array(scores if scores is not None else [0.9] * n, dtype=np.float64),
        np.zeros(n, dtype=np.int64),
        np.array(feats, dtype=np.float32).reshape(n, -1),
    )


def unit(i: int, dim: int = 8) -> np.ndarray:
    """The i-th basis vector (distinct, orthogonal descriptors)."""
    v = np.zeros(dim, dtype=np.float32)
    v[i] = 1.0
    return v
