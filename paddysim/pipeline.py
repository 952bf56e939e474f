"""Perception on simulated frames: detector (YOLO or oracle) → appearance → deep SORT.

``default_config()`` lists every setting (highway-env style); ``build(config, seed)``
merges the user's partial config and returns a :class:`PerceptionPipeline`, a callable
``(frame, ground_truth) -> FrameResult`` that also keeps per-stage timings. Keys such as
``detector.conf_threshold`` or ``tracker.max_age`` are what ``paddysim sweep --set``
changes.
"""

from __future__ import annotations

import copy
import time
from dataclasses import fields
from pathlib import Path

import numpy as np

from paddysim.camera import Frame
from paddysim.oracle import OracleConfig, OracleDetector
from paddysim.rng import stream
from paddysim.runner import FrameResult
from perception.errors import InputError

ASSETS = Path(__file__).resolve().parents[1] / "assets" / "models"
DEFAULT_WEIGHTS = ASSETS / "yolov3-paddy-lite.pt"
DEFAULT_ENCODER = ASSETS / "encoder.pt"


def default_config() -> dict:
    """Every perception setting with its default."""
    return {
        "detector": {"kind": "yolo", "weights": None, "conf_threshold": 0.3, "nms_iou": 0.45,
                     "threads": 2},
        "oracle": {f.name: f.default for f in fields(OracleConfig)},
        "encoder": {"kind": "auto", "weights": None, "threads": 1},
        "tracker": {"kind": "deepsort", "min_confidence": 0.3, "max_cosine_distance": 0.2,
                    "nn_budget": 100, "max_age": 30, "n_init": 3, "max_iou_distance": 0.7,
                    "nms_max_overlap": 1.0, "min_detection_height": 0.0,
                    "lambda_motion": 0.0},
    }


def merge_config(user: dict | None, base: dict | None = None, where: str = "config") -> dict:
    """``base`` (default: :func:`default_config`) updated with ``user``; unknown keys are an
    InputError naming the key."""
    out = copy.deepcopy(base if base is not None else default_config())
    for key, value in (user or {}).items():
        if key not in out:
            raise InputError(f"{where}: unknown setting {key!r} (known: {', '.join(out)})")
        if isinstance(out[key], dict):
            if not isinstance(value, dict):
                raise InputError(f"{where}: {key} must be a mapping, got {value!r}")
            out[key] = merge_config(value, out[key], f"{where}.{key}")
        else:
            out[key] = value
    return out


def set_dotted(config: dict, dotted: str, value) -> None:
    """``config['a']['b'] = value`` for ``dotted`` = 'a.b' (keys must exist)."""
    keys = dotted.split(".")
    node = config
    for k in keys[:-1]:
        if k not in node or not isinstance(node[k], dict):
            raise InputError(f"unknown setting {dotted!r}")
        node = node[k]
    if keys[-1] not in node:
        raise InputError(f"unknown setting {dotted!r} (known under {'.'.join(keys[:-1])}: "
                         f"{', '.join(node)})")
    node[keys[-1]] = value


class PerceptionPipeline:
    """Detector → encoder → tracker for one run; per-stage wall times in ``timings``."""

    def __init__(self, config: dict, seed: int) -> None:
        self.config = config
        det = config["detector"]
        self.kind = det["kind"]
        self.timings: dict[str, list[float]] = {"detect": [], "encode": [], "track": []}
        if self.kind == "yolo":
            from perception.detector import Detector

            weights = Path(det["weights"]) if det["weights"] else DEFAULT_WEIGHTS
            if not weights.is_file():
                raise InputError(f"{weights}: no detector weights there; give --weights FILE, "
                                 "run `make models`, or use --detector oracle")
            self.detector = Detector.from_weights(weights, threads=det["threads"],
                                                  conf_threshold=det["conf_threshold"],
                                                  nms_iou=det["nms_iou"])
        elif self.kind == "oracle":
            self.oracle = OracleDetector(OracleConfig(**config["oracle"]),
                                         stream(seed, "oracle"))
        else:
            raise InputError(f"detector.kind: {self.kind!r} is not one of yolo, oracle")
        trk = config["tracker"]
        self.tracker = None
        if trk["kind"] == "deepsort":
            from perception.tracking import Tracker, TrackerConfig

            params = {k: v for k, v in trk.items() if k != "kind"}
            self.tracker = Tracker(TrackerConfig(**params))
            self.encoder = self._encoder(config["encoder"])
        elif trk["kind"] != "none":
            raise InputError(f"tracker.kind: {trk['kind']!r} is not one of deepsort, none")

    @staticmethod
    def _encoder(cfg: dict):
        from perception.tracking import HistogramEncoder

        kind = cfg["kind"]
        weights = Path(cfg["weights"]) if cfg["weights"] else DEFAULT_ENCODER
        if kind == "histogram" or (kind == "auto" and not weights.is_file()):
            return HistogramEncoder()
        if kind == "constant":
            return None
        from perception.tracking import AppearanceEncoder

        return AppearanceEncoder.from_weights(weights, threads=cfg["threads"])

    @property
    def encoder_name(self) -> str:
        if self.tracker is None:
            return "none"
        return "constant" if self.encoder is None else type(self.encoder).__name__

    def __call__(self, frame: Frame, gts: list) -> FrameResult:
        t0 = time.perf_counter()
        if self.kind == "yolo":
            dets = self.detector([frame.rgb])[0]
        else:
            dets = self.oracle(frame.rgb.shape[1], frame.rgb.shape[0], gts)
        t1 = time.perf_counter()
        self.timings["detect"].append(t1 - t0)
        if self.tracker is None:
            return FrameResult(dets, [])
        features = None
        if self.encoder is not None and len(dets):
            features = self.encoder(frame.rgb, dets[:, :4])
        t2 = time.perf_counter()
        from perception.tracking import CameraModel

        tracks = self.tracker.update(dets[:, :4], dets[:, 4], dets[:, 5].astype(int), features,
                                     camera=CameraModel(frame.K, frame.world_from_camera))
        t3 = time.perf_counter()
        self.timings["encode"].append(t2 - t1)
        self.timings["track"].append(t3 - t2)
        return FrameResult(dets, tracks)

    def timing_ms(self) -> dict[str, float]:
        """Median ms per frame of each stage."""
        return {f"{k}_ms": round(1000 * float(np.median(v)), 3) if v else 0.0
                for k, v in self.timings.items()}


def build(config: dict | None, seed: int) -> PerceptionPipeline:
    return PerceptionPipeline(merge_config(config), seed)
