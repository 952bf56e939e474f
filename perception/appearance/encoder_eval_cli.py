"""The parser of ``perception evaluate-encoder`` (see
:mod:`perception.appearance.encoder_eval`), light at import: numpy, torch and the crop
readers load only when the command runs."""

from __future__ import annotations

import argparse

from perception.clitools import bounded, lazy, positive


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "evaluate-encoder", help="re-identification rank-1 / mAP and cost of descriptors",
        description="Score appearance descriptors on identity crops (DIR/<scene>-<actor>/"
        "*.jpg, as `paddysim dataset --crops` writes them): rank-1 and mAP with each "
        "query's own scene as the gallery (look-alikes) and with all crops, and ms per "
        "10 crops.")
    p.add_argument("--crops", required=True, help="crops folder (one sub-folder per identity)")
    p.add_argument("--encoder", action="append", default=None, metavar="KIND",
                   help="cnn (shipped), cnn:FILE, histogram, constant or python:…; repeat "
                        "to compare (default: cnn, histogram, constant)")
    p.add_argument("--min-gap", type=bounded(int, 0), default=2,
                   help="frames between a query and its identity's gallery crops (default 2)")
    p.add_argument("--threads", type=positive(int), default=1)
    p.add_argument("--runtime", choices=("torch", "onnxruntime"), default="torch",
                   help="the CNN's runtime (encoder.runtime; default torch)")
    p.add_argument("--json", dest="json_out", default=None)
    p.set_defaults(func=lazy("perception.appearance.encoder_eval"))
