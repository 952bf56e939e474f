"""One frame's detections as stacked arrays (the reference's ``Detection``, batched).

Dtypes follow the reference: boxes and features are stored as float32, so every derived
quantity (centre, aspect ratio, IoU areas) rounds exactly as it does there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.columns import Columns


@dataclass(frozen=True)
class Detections(Columns):
    """``N`` detections of one frame.

    Attributes:
        tlwh: ``(N, 4)`` float32 top-left x, y, width, height (px).
        confidence: ``(N,)`` float64 detector scores.
        class_id: ``(N,)`` int64 class indices (0 person, 1 water buffalo, ...).
        feature: ``(N, D)`` float32 appearance descriptors (any scale; normalised on use).
    """

    tlwh: np.ndarray
    confidence: np.ndarray
    class_id: np.ndarray
    feature: np.ndarray

    @classmethod
    def from_arrays(
        cls,
        tlwh: np.ndarray,
        confidence: np.ndarray,
        class_id: np.ndarray,
        feature: np.ndarray,
    ) -> Detections:
        """Build from array-likes, casting to the reference's dtypes; checks shapes."""
        tlwh = np.asarray(tlwh, dtype=np.float32).reshape(-1, 4)
        n = len(tlwh)
        confidence = np.asarray(confidence, dtype=np.float64).reshape(n)
        class_id = np.asarray(class_id, dtype=np.int64).reshape(n)
        feature = np.asarray(feature, dtype=np.float32)
        if feature.ndim != 2 or len(feature) != n:
            raise ValueError(f"features must have shape (N, D) with N={n}, got {feature.shape}")
        return cls(tlwh, confidence, class_id, feature)

    def to_xyah(self) -> np.ndarray:
        """``(N, 4)`` float32 centre x, centre y, aspect ratio w/h, height."""
        return self.xyah_of(self.tlwh)

    @staticmethod
    def xyah_of(tlwh: np.ndarray) -> np.ndarray:
        """``(N, 4)`` boxes x, y, w, h → centre x, centre y, aspect ratio w/h, height."""
        ret = tlwh.copy()
        ret[:, :2] += ret[:, 2:] / 2
        ret[:, 2] /= ret[:, 3]
        return ret

    def to_tlbr(self) -> np.ndarray:
        """``(N, 4)`` float32 x1, y1, x2, y2."""
        ret = self.tlwh.copy()
        ret[:, 2:] += ret[:, :2]
        return ret

