"""An encoder plug-in: ``make_encoder(config) -> object with encode(image, boxes)``.

``encode`` gets the RGB uint8 image and the frame's boxes ``(N, 4)`` (x1, y1, x2, y2,
pixels) and returns ``(N, D)`` float descriptors (any scale: trackers normalise them).
"""

from __future__ import annotations

import numpy as np


class MeanColourEncoder:
    """The mean and standard deviation of R, G, B in the central half of each box."""

    def encode(self, image: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        h, w = image.shape[:2]
        out = np.zeros((len(boxes), 6), np.float32)
        for k, (x1, y1, x2, y2) in enumerate(np.asarray(boxes, dtype=np.float64)):
            cx, cy, hw, hh = (x1 + x2) / 2, (y1 + y2) / 2, (x2 - x1) / 4, (y2 - y1) / 4
            a, b = int(np.clip(cx - hw, 0, w - 1)), int(np.clip(cx + hw + 1, 1, w))
            c, d = int(np.clip(cy - hh, 0, h - 1)), int(np.clip(cy + hh + 1, 1, h))
            patch = image[c:max(d, c + 1), a:max(b, a + 1)].reshape(-1, 3) / 255.0
            out[k] = np.concatenate([patch.mean(axis=0), patch.std(axis=0)]) + 1e-3
        return out


def make_encoder(config: dict) -> MeanColourEncoder:
    """The factory (``python:paddy_plugins.encoder:make_encoder``)."""
    return MeanColourEncoder()
