"""The perception settings groups, declared once: ``detector``, ``encoder``, ``tracker``.

``perception.build.default_config()`` is :func:`perception_defaults`; the tracker's
dataclasses (:mod:`perception.tracking.config`, the variants) take their defaults and
ranges from :data:`TRACKER`. The tracker's defaults are the closed loop's
(``min_confidence`` 0.3, ``nn_budget`` 100); the reference application's
(deep_sort_app.py: 0.8, unbounded) are the ``reference`` preset.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from perception.settings.core import Group, Setting

PLUGIN_FORM = "python:MODULE_OR_FILE.py:FACTORY"
TRACKER_KINDS = ("deepsort", "sort", "bytetrack", "strongsort")


def _input_size(value: Any, key: str) -> None:
    from perception.detector.input_size import parse_input_size

    parse_input_size(value, key)


DETECTOR = Group("detector", "the detector of the stack (not the simulator's oracle)", {
    "kind": Setting("choice", "yolo", "which detector: the trained YOLOv3, the simulator's "
                    "oracle, an ONNX file or a plug-in", choices=("yolo", "oracle"),
                    prefixes=("onnx:", "python:"), forms=("onnx:FILE.onnx", PLUGIN_FORM)),
    "weights": Setting("path", None, "YOLO weights file; null = the shipped model",
                       nullable=True),
    "conf_threshold": Setting("float", 0.3, "boxes scoring below are dropped",
                              minimum=0.0, maximum=1.0),
    "nms_iou": Setting("float", 0.45, "IoU above which NMS suppresses the lower box",
                       minimum=0.0, maximum=1.0),
    "box_merge": Setting("float", 0.6, "IoU above which boxes of one object are merged "
                         "(0 = off)", minimum=0.0, maximum=1.0, exclusive_maximum=True),
    "threads": Setting("int", 2, "torch / onnxruntime threads; null = the library's choice",
                       minimum=1, maximum=256, nullable=True),
    "precision": Setting("choice", "auto", "the network's arithmetic: auto = int8 where "
                         "onnxruntime runs the network and the weights have their own "
                         "NAME-int8.onnx at this input, else fp32; fp32; bf16 (torch, needs a "
                         "CPU with native bfloat16); int8 (onnxruntime, the weights' "
                         "NAME-int8.onnx made by perception export onnx --int8)",
                         choices=("auto", "fp32", "bf16", "int8")),
    "runtime": Setting("choice", "auto", "yolo only: run the weights in torch, or export "
                       "them to ONNX and run onnxruntime; auto = onnxruntime where it is "
                       "installed (CPU, fp32 or int8), else torch",
                       choices=("torch", "onnxruntime", "auto")),
    "device": Setting("choice", "cpu", "yolo with the torch runtime only: where the network "
                      "runs (cuda needs a GPU that torch sees)", choices=("cpu", "cuda")),
    "input_size": Setting("size", None, "yolo only: network input; null = the weights' own",
                          unit="px", nullable=True, check=_input_size),
}, options=True)

ENCODER = Group("encoder", "the appearance descriptor of the tracker", {
    "kind": Setting("choice", "auto", "auto = the shipped CNN if present, else the colour "
                    "histogram; constant = no appearance",
                    choices=("auto", "cnn", "histogram", "constant"), prefixes=("python:",),
                    forms=(PLUGIN_FORM,)),
    "weights": Setting("path", None, "CNN weights file; null = the shipped encoder",
                       nullable=True),
    "threads": Setting("int", 1, "threads of the CNN (torch's, process-wide; "
                       "onnxruntime's intra-op threads with that runtime)", minimum=1,
                       maximum=256, nullable=True),
    "runtime": Setting("choice", "auto", "cnn only: run the weights in torch or export "
                       "them to ONNX and run onnxruntime (same descriptors to 1e-4 cosine, "
                       "faster; see perception bench encoder); auto = onnxruntime where it "
                       "is installed, else torch",
                       choices=("torch", "onnxruntime", "auto")),
}, options=True)

_VARIANT = "null = the variant's own default"
TRACKER = Group("tracker", "the multi-object tracker (shared keys; the variant keys apply "
                "to the kinds named)", {
    "kind": Setting("choice", "deepsort", "which tracker (none = detections only)",
                    choices=(*TRACKER_KINDS, "none"), prefixes=("python:",),
                    forms=(PLUGIN_FORM,)),
    "min_confidence": Setting("float", 0.3, "detections scoring below are dropped first",
                              minimum=0.0, maximum=1.0),
    "max_cosine_distance": Setting("float", 0.2, "appearance gate of the matching cascade",
                                   minimum=0.0, maximum=2.0),
    "nn_budget": Setting("int", 100, "gallery size per track; null = unbounded",
                         minimum=1, maximum=100_000, nullable=True),
    "max_age": Setting("int", 30, "misses after which a confirmed track is deleted "
                       "(sort, bytetrack: 0 allowed)", unit="frames", minimum=1,
                       maximum=100_000),
    "n_init": Setting("int", 3, "hits for a tentative track to be confirmed", unit="frames",
                      minimum=1, maximum=10_000),
    "max_iou_distance": Setting("float", 0.7, "gate 1 - IoU of the IoU matching stage",
                                minimum=0.0, maximum=1.0),
    "nms_max_overlap": Setting("float", 1.0, "NMS before tracking, 1 = no suppression",
                               minimum=0.0, maximum=1.0),
    "min_detection_height": Setting("float", 0.0, "detections lower than this are dropped",
                                    unit="px", minimum=0.0, maximum=100_000.0),
    "ego_motion": Setting("bool", False, "hand the tracker the camera's image motion "
                          "before each frame"),
    "lambda_motion": Setting("float", None, f"deepsort, strongsort: weight of the "
                             f"Mahalanobis distance in the cost (Eq. 7); {_VARIANT} "
                             "(0, 0.02)", minimum=0.0, maximum=1.0, nullable=True),
    "high_confidence": Setting("float", None, f"bytetrack: first-association score; "
                               f"{_VARIANT} (0.6)", minimum=0.0, maximum=1.0, nullable=True),
    "new_track_confidence": Setting("float", None, f"sort, bytetrack: score to start a "
                                    f"track; {_VARIANT} (min_confidence, 0.7)", minimum=0.0,
                                    maximum=1.0, nullable=True),
    "ema_alpha": Setting("float", None, f"strongsort: EMA weight of the old appearance; "
                         f"{_VARIANT} (0.9)", minimum=0.0, maximum=1.0,
                         exclusive_maximum=True, nullable=True),
    "nsa": Setting("bool", None, f"strongsort: score-scaled measurement noise; {_VARIANT} "
                   "(true)", nullable=True),
    "cascade": Setting("bool", None, f"strongsort: keep the matching cascade; {_VARIANT} "
                       "(false)", nullable=True),
}, options=True,
    kinds={kind: {"max_age": Setting("int", 30, "misses after which a track is deleted",
                                     unit="frames", minimum=0, maximum=100_000)}
           for kind in ("sort", "bytetrack")},
    presets={"reference": {"min_confidence": 0.8, "nn_budget": None}})

PERCEPTION = Group("", "the perception stack's settings",
                   groups={"detector": DETECTOR, "encoder": ENCODER, "tracker": TRACKER})

GROUPS: dict[str, Group] = {"detector": DETECTOR, "tracker": TRACKER, "encoder": ENCODER}


def tracker_default(name: str) -> Any:
    """The tracker setting ``name``'s default (for the dataclasses)."""
    return TRACKER.settings[name].default


def check_tracker_fields(obj: object, kind: str, where: str = "tracker settings") -> None:
    """Check a tracker dataclass's fields against :data:`TRACKER` (the ranges of
    ``kind``; ``lambda_motion`` must be a number here); an InputError naming the field
    otherwise."""
    from dataclasses import fields

    for f in fields(obj):  # type: ignore[arg-type]
        if f.name in TRACKER.settings:
            value = getattr(obj, f.name)
            setting = TRACKER.setting_for(f.name, kind)
            if value is None and f.name == "lambda_motion":
                setting = replace(setting, nullable=False)
            setting.validate(value, f.name, where)
