"""The paper's improved two-scale YOLOv3 (and the standard three-scale one) in plain PyTorch.

Public API: :class:`Detector` (inference on RGB uint8 images), :func:`build_model`
(a fresh network for a named config) and :data:`CONFIGS` (the named configs
``yolov3``, ``yolov3-paddy``, ``yolov3-paddy-lite`` — the CPU default — and ``yolov3-lite``).

Importing the package (or a light module of it: ``configs``, ``input_size``) does not
import torch; ``Detector``, ``YOLOv3`` and ``build_model`` load it on first access.
"""

from __future__ import annotations

from perception.detector.configs import CONFIGS, DEFAULT_CONFIG, DetectorConfig

__all__ = ["CONFIGS", "DEFAULT_CONFIG", "Detector", "DetectorConfig", "YOLOv3", "build_model"]

_LAZY = {"Detector": "perception.detector.detector", "YOLOv3": "perception.detector.model",
         "build_model": "perception.detector.model"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'perception.detector' has no attribute {name!r}")
