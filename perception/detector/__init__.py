"""The paper's improved two-scale YOLOv3 (and the standard three-scale one) in plain PyTorch.

Public API: :class:`Detector` (inference on RGB uint8 images), :func:`build_model`
(a fresh network for a named config) and :data:`CONFIGS` (the named configs
``yolov3``, ``yolov3-paddy``, ``yolov3-paddy-lite`` — the CPU default — and ``yolov3-lite``).
"""

from perception.detector.configs import CONFIGS, DEFAULT_CONFIG, DetectorConfig
from perception.detector.detector import Detector
from perception.detector.model import YOLOv3, build_model

__all__ = ["CONFIGS", "DEFAULT_CONFIG", "Detector", "DetectorConfig", "YOLOv3", "build_model"]
