"""The detector flags of the dataset tools (``detector-misses``, ``label-audit``): weights,
confidence and ``--set detector.KEY=VALUE``, built through the one stack builder
(:func:`perception.build.build_detector`), so that every detector setting of the closed
loop (``input_size``, ``runtime``, ``precision``, ``box_merge``, ``nms_iou``, ``threads``)
applies there too, with the closed loop's defaults."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from perception.clitools import fraction
from perception.errors import InputError

if TYPE_CHECKING:
    from perception.stack import Detect


def add_detector_arguments(p: argparse.ArgumentParser, weights_required: bool) -> None:
    """``--weights``, ``--conf`` and ``--set detector.KEY=VALUE`` on ``p``."""
    p.add_argument("--weights", required=weights_required, default=None,
                   help="detector weights (.pt)")
    p.add_argument("--conf", type=fraction, default=0.3,
                   help="confidence threshold, the closed loop's operating point (default 0.3)")
    p.add_argument("--set", dest="settings", action="append", default=[], metavar="KEY=VALUE",
                   help="a detector setting, e.g. detector.input_size=640x480 or "
                        "detector.box_merge=0 (see `paddysim settings detector`)")


def detector_config(args: argparse.Namespace) -> dict:
    """The ``detector`` settings group from the flags, every value checked against the
    settings schema before any work starts (InputError naming the flag or key)."""
    from paddysim.loop import pipeline
    from paddysim.util.settings import apply_settings, parse_assignment

    if not 0.0 < args.conf < 1.0:
        raise InputError(f"--conf {args.conf}: expected a confidence between 0 and 1.")
    for item in args.settings:
        key, _ = parse_assignment(item)
        if not key.startswith("detector.") or key in ("detector.kind", "detector.weights"):
            raise InputError(f"--set {key}: this command takes detector.* settings only "
                             "(the detector is the --weights file; its kind is yolo).")
    config = pipeline.default_config()
    config["detector"].update(kind="yolo", weights=args.weights, conf_threshold=args.conf)
    config = apply_settings(config, args.settings, schema=pipeline.SCHEMA)
    return config["detector"]


def build_detect(args: argparse.Namespace) -> Detect:
    """``detect(rgb image) -> (N, 6)`` x1, y1, x2, y2, score, class for the flags."""
    from perception.build import build_detector

    cfg = detector_config(args)
    if not Path(cfg["weights"]).is_file():
        raise InputError(f"--weights {cfg['weights']}: no such file")
    return build_detector(cfg)
