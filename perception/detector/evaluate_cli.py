"""The parser of ``perception evaluate`` (see :mod:`perception.detector.evaluate`), light at
import: torch, numpy and the dataset readers load only when the command runs."""

from __future__ import annotations

import argparse

from perception.clitools import bounded, fraction, lazy, positive
from perception.detector.defaults import BOX_MERGE


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("evaluate", help="score detectors on a labelled dataset")
    p.add_argument("--weights", action="append", required=True,
                   help="a weights file; repeat to compare models side by side")
    p.add_argument("--data", required=True, action="append",
                   help="dataset folder (YOLO txt or VOC XML); repeat to score several "
                        "as one pooled set")
    p.add_argument("--max-images", type=positive(int), default=None)
    p.add_argument("--conf-threshold", type=fraction, default=0.05,
                   help="low, so that AP sees the whole precision-recall curve")
    p.add_argument("--box-merge", type=bounded(float, 0.0, 1.0), default=BOX_MERGE, metavar="IOU",
                   help="kept boxes average their NMS cluster above this IoU; 0 = plain NMS "
                        f"(default {BOX_MERGE}, as in the closed loop)")
    p.add_argument("--img-size", default=None,
                   help="network input side in px or WIDTHxHEIGHT, multiples of 32 "
                        "(default: the weights' own)")
    p.add_argument("--threads", type=positive(int), default=2)
    p.add_argument("--precision", choices=("fp32", "bf16", "int8"), default="fp32",
                   help="the network's arithmetic (bf16: torch, needs a CPU with AVX512-BF16 "
                        "or AMX; int8: onnxruntime, the weights' NAME-int8.onnx)")
    p.add_argument("--runtime", choices=("torch", "onnxruntime", "auto"), default="torch",
                   help="torch, or the weights exported to ONNX and run by onnxruntime "
                        "(as detector.runtime; int8 implies onnxruntime)")
    p.add_argument("--json", dest="json_out", default=None)
    p.set_defaults(func=lazy("perception.detector.evaluate"))
