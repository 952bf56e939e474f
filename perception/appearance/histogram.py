"""A colour-histogram appearance descriptor: the no-weights fallback of the encoder."""

from __future__ import annotations

import cv2
import numpy as np

from perception.appearance.crops import box_slices


class HistogramEncoder:
    """Hue–saturation histograms of the upper and lower half of each box.

    ``bins_h × bins_s`` bins per half (default 8 × 8, so D = 128), square-rooted (Hellinger)
    and L2-normalised. Boxes entirely outside the image get a constant unit vector.
    """

    def __init__(self, bins_h: int = 8, bins_s: int = 8) -> None:
        self.bins_h, self.bins_s = int(bins_h), int(bins_s)
        self.dim = 2 * self.bins_h * self.bins_s

    def __call__(self, image_rgb: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        """Descriptors of ``boxes`` (N, 4) x1, y1, x2, y2 px in ``image_rgb`` (H, W, 3) uint8.

        Returns:
            ``(N, D)`` float32, each row of unit L2 norm.
        """
        image = np.asarray(image_rgb)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ValueError(f"image must be HxWx3 uint8, got {image.shape} {image.dtype}")
        windows = box_slices(image.shape, boxes)
        out = np.full((len(windows), self.dim), 1.0 / np.sqrt(self.dim), dtype=np.float32)
        if not windows:
            return out
        hsv = cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2HSV)
        hb, sb = self.bins_h, self.bins_s
        for i, win in enumerate(windows):
            if win is None:
                continue
            crop = hsv[win]
            half = max(1, crop.shape[0] // 2)
            parts = (crop[:half], crop[half:] if crop.shape[0] > 1 else crop)
            hists = []
            for part in parts:
                hq = (part[:, :, 0].astype(np.int32) * hb) // 180
                sq = (part[:, :, 1].astype(np.int32) * sb) // 256
                hists.append(np.bincount((hq * sb + sq).ravel(), minlength=hb * sb))
            v = np.sqrt(np.concatenate(hists).astype(np.float32))
            out[i] = v / max(float(np.linalg.norm(v)), 1e-12)
        return out
