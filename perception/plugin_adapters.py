"""Detector and encoder plug-ins behind the stack's calls, their results checked.

A plug-in that raises, or returns an array of the wrong shape or with non-finite values,
stops the run with a :class:`~perception.tracking.registry.PluginError` that names it
(and, from a worker process, comes back to the parent with that message).
"""

from __future__ import annotations

import numpy as np

from perception.tracking.registry import PluginError


class DetectorAdapter:
    """``detect(image (H, W, 3) uint8 RGB) -> (N, 6) float32`` of a detector plug-in."""

    def __init__(self, detector: object, name: str) -> None:
        self.detector, self.name = detector, name

    def detect(self, image: np.ndarray) -> np.ndarray:
        """The plug-in's boxes x1, y1, x2, y2, score, class_id (px; class 0 or 1)."""
        try:
            out = self.detector.detect(image)  # type: ignore[attr-defined]
        except Exception as err:  # noqa: BLE001 - the plug-in's own failure, named
            raise PluginError(f"detector plug-in {self.name}: detect() raised "
                              f"{type(err).__name__}: {err}") from None
        try:
            dets = np.asarray(out, dtype=np.float32)
        except (TypeError, ValueError):
            raise PluginError(f"detector plug-in {self.name}: detect() returned "
                              f"{type(out).__name__}, not an (N, 6) array") from None
        if dets.size == 0:
            return np.zeros((0, 6), np.float32)
        if dets.ndim != 2 or dets.shape[1] != 6:
            raise PluginError(f"detector plug-in {self.name}: detect() returned shape "
                              f"{dets.shape}; expected (N, 6) x1, y1, x2, y2, score, class_id")
        if not np.isfinite(dets).all():
            raise PluginError(f"detector plug-in {self.name}: detect() returned a non-finite "
                              "value")
        cls = dets[:, 5]
        if ((cls != np.round(cls)) | (cls < 0)).any():
            raise PluginError(f"detector plug-in {self.name}: class_id must be a whole number "
                              "from 0 (0 person, 1 water_buffalo)")
        return dets


class EncoderAdapter:
    """``(image, boxes (N, 4) xyxy px) -> (N, D) float32`` of an encoder plug-in
    (its method ``encode(image, boxes)``)."""

    def __init__(self, encoder: object, name: str) -> None:
        self.encoder, self.name = encoder, name

    def __call__(self, image: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        try:
            out = self.encoder.encode(image, boxes)  # type: ignore[attr-defined]
            feats = np.asarray(out, dtype=np.float32)
        except Exception as err:  # noqa: BLE001 - the plug-in's own failure, named
            raise PluginError(f"encoder plug-in {self.name}: encode() raised "
                              f"{type(err).__name__}: {err}") from None
        if feats.ndim != 2 or len(feats) != len(boxes) or feats.shape[1] < 1:
            raise PluginError(f"encoder plug-in {self.name}: encode() returned shape "
                              f"{feats.shape} for {len(boxes)} boxes; expected (N, D)")
        if not np.isfinite(feats).all():
            raise PluginError(f"encoder plug-in {self.name}: encode() returned a non-finite "
                              "value")
        return feats
