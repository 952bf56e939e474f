"""Perception on simulated frames: detector (YOLO or oracle) → appearance → deep SORT.

``default_config()`` lists every setting (highway-env style); ``build(config, seed)``
merges the user's partial config and returns a :class:`PerceptionPipeline`, a callable
``(frame, ground_truth) -> FrameResult`` that also keeps per-stage timings. Keys such as
``detector.conf_threshold`` or ``tracker.max_age`` are what ``paddysim sweep --set``
changes.
"""

from __future__ import annotations

import copy
from dataclasses import fields
from pathlib import Path

from paddysim.camera import Frame
from paddysim.ego_motion import EgoMotion
from paddysim.oracle import OracleConfig, OracleDetector
from paddysim.rng import stream
from paddysim.runner import FrameResult
from perception import assets
from perception.errors import InputError
from perception.stack import PerceptionStack
from perception.tracking.registry import build_tracker, uses_appearance

# Variant settings (perception.tracking.registry); None = the variant's own default:
# lambda_motion (deepsort 0, strongsort 0.02), high_confidence / new_track_confidence
# (bytetrack 0.6 / 0.7; sort starts tracks from min_confidence), ema_alpha, nsa, cascade
# (strongsort 0.9, true, false).
VARIANT_SETTINGS = {"lambda_motion": None, "high_confidence": None,
                    "new_track_confidence": None, "ema_alpha": None, "nsa": None,
                    "cascade": None}
DEFAULT_WEIGHTS = assets.DETECTOR_WEIGHTS
DEFAULT_ENCODER = assets.ENCODER_WEIGHTS


def default_config() -> dict:
    """Every perception setting with its default."""
    return {
        "detector": {"kind": "yolo", "weights": None, "conf_threshold": 0.3, "nms_iou": 0.45,
                     "threads": 2, "precision": "fp32"},
        "oracle": {f.name: f.default for f in fields(OracleConfig)},
        "encoder": {"kind": "auto", "weights": None, "threads": 1},
        "tracker": {"kind": "deepsort", "min_confidence": 0.3, "max_cosine_distance": 0.2,
                    "nn_budget": 100, "max_age": 30, "n_init": 3, "max_iou_distance": 0.7,
                    "nms_max_overlap": 1.0, "min_detection_height": 0.0,
                    "ego_motion": False, **VARIANT_SETTINGS},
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
    """Detector → encoder → tracker for one run (a :class:`perception.stack.PerceptionStack`
    fed with simulator frames; the oracle detector reads the frame's ground truth)."""

    def __init__(self, config: dict, seed: int) -> None:
        self.config = config
        det = config["detector"]
        self.kind = det["kind"]
        detect = None
        if self.kind == "yolo":
            from perception.detector import Detector
            from perception.detector.detector import check_precision

            weights = Path(det["weights"]) if det["weights"] else DEFAULT_WEIGHTS
            if not weights.is_file():
                raise InputError(f"{weights}: no detector weights there; give --weights FILE, "
                                 "run `make models`, or use --detector oracle")
            precision = check_precision(str(det["precision"]), "detector.precision")
            detector = Detector.from_weights(weights, threads=det["threads"],
                                             conf_threshold=det["conf_threshold"],
                                             nms_iou=det["nms_iou"], precision=precision)
            detect = detector.detect
        elif self.kind == "oracle":
            self.oracle = OracleDetector(OracleConfig(**config["oracle"]),
                                         stream(seed, "oracle"))
        else:
            raise InputError(f"detector.kind: {self.kind!r} is not one of yolo, oracle")
        trk = config["tracker"]
        params = {k: v for k, v in trk.items() if k not in ("kind", "ego_motion")}
        try:
            tracker = build_tracker(str(trk["kind"]), params)
        except ValueError as err:
            raise InputError(str(err)) from None
        encoder = self._encoder(config["encoder"]) \
            if tracker is not None and uses_appearance(trk["kind"]) else None
        self.ego_motion = EgoMotion() if trk["ego_motion"] and tracker is not None else None
        self.encoder = encoder
        self.tracker = tracker
        self.stack = PerceptionStack(detect, encoder, tracker)

    @staticmethod
    def _encoder(cfg: dict):
        from perception.tracking import HistogramEncoder

        kind = cfg["kind"]
        weights = Path(cfg["weights"]) if cfg["weights"] else DEFAULT_ENCODER
        if kind == "constant":
            return None
        if kind == "histogram" or (kind == "auto" and not weights.is_file()):
            return HistogramEncoder()
        if kind not in ("auto", "cnn"):
            raise InputError(f"encoder.kind: {kind!r} is not one of auto, cnn, histogram, "
                             "constant")
        if not weights.is_file():
            raise InputError(f"{weights}: no appearance-encoder weights there")
        from perception.tracking import AppearanceEncoder

        return AppearanceEncoder.from_weights(weights, threads=cfg["threads"])

    @property
    def encoder_name(self) -> str:
        if self.tracker is None or self.encoder is None and not \
                uses_appearance(self.config["tracker"]["kind"]):
            return "none"
        return "constant" if self.encoder is None else type(self.encoder).__name__

    def __call__(self, frame: Frame, gts: list) -> FrameResult:
        from perception.tracking import CameraModel

        given = None
        if self.kind == "oracle":
            given = self.oracle(frame.rgb.shape[1], frame.rgb.shape[0], gts)
        if self.ego_motion is not None:
            self.tracker.apply_ego_motion(self.ego_motion(frame))
        dets, tracks = self.stack.step(frame.rgb, given,
                                       camera=CameraModel(frame.K, frame.world_from_camera))
        return FrameResult(dets, tracks)

    def timing_ms(self) -> dict[str, float]:
        """Median ms per frame of each stage."""
        return self.stack.timing_ms()


def build(config: dict | None, seed: int) -> PerceptionPipeline:
    return PerceptionPipeline(merge_config(config), seed)
