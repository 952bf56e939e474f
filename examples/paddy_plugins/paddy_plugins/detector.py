"""A detector plug-in: ``make_detector(config) -> object with detect(image)``.

``config`` is the ``detector.*`` settings (``kind``, ``weights``, ``conf_threshold``,
``nms_iou``, ``box_merge``, ``threads``, ``precision``, ``options``). ``detect`` takes an RGB uint8
``(H, W, 3)`` image and returns an ``(N, 6)`` float array ``x1, y1, x2, y2, score,
class_id`` in pixels (class 0 person, 1 water_buffalo).
"""

from __future__ import annotations

import numpy as np

from perception.settings import Setting

# the schema of this plug-in's own settings (``--set detector.options.KEY=…``), checked
# right after the import: an unknown key, a wrong type or a value out of range exits 2
OPTIONS = {"min_height": Setting("float", 0.0, "boxes lower than this are dropped", "px",
                                 minimum=0.0, maximum=10_000.0)}


class TallBoxDetector:
    """The project's YOLO, keeping only boxes at least ``min_height`` pixels tall."""

    def __init__(self, weights: str | None, conf_threshold: float, nms_iou: float,
                 threads: int | None, min_height: float, box_merge: float = 0.0) -> None:
        from perception import assets
        from perception.detector import Detector

        self.net = Detector.from_weights(weights or assets.DETECTOR_WEIGHTS, threads=threads,
                                         conf_threshold=conf_threshold, nms_iou=nms_iou,
                                         box_merge=box_merge)
        self.min_height = float(min_height)

    def detect(self, image: np.ndarray) -> np.ndarray:
        boxes = self.net.detect(image)
        return boxes[boxes[:, 3] - boxes[:, 1] >= self.min_height]


def make_detector(config: dict) -> TallBoxDetector:
    """The factory named on the command line (``python:paddy_plugins.detector:make_detector``)."""
    options = config.get("options") or {}
    return TallBoxDetector(config.get("weights"), config["conf_threshold"], config["nms_iou"],
                           config.get("threads"), options["min_height"],
                           config.get("box_merge", 0.0))
