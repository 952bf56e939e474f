"""`paddysim pem fit RUN_DIR… --out pem.json` and `paddysim pem report pem.json`: the
perception error model that ``obs="pem"`` samples from (see :mod:`paddysim.pem`)."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("pem", help="perception error model: fit from runs, report")
    sub = p.add_subparsers(dest="pem_command", required=True)
    f = sub.add_parser("fit", help="fit a model from closed-loop run folders")
    f.add_argument("runs", nargs="+", metavar="RUN_DIR", help="run folders (gt.jsonl, "
                   "det.txt, tracks.txt), e.g. from `paddysim run scenario NAME --out DIR`")
    f.add_argument("--out", required=True, help="the model file to write (pem.json)")
    f.add_argument("--match-iou", type=float, default=0.3, help="box match IoU (0.3)")
    f.set_defaults(func=fit_main)
    r = sub.add_parser("report", help="print a model's figures and draw its curves")
    r.add_argument("model", help="a pem.json")
    r.add_argument("--out", default=None, help="PNG to write (default: next to the model)")
    r.set_defaults(func=report_main)


def fit_main(args: argparse.Namespace) -> int:
    from paddysim.fileio import write_json_atomic
    from paddysim.pem.fit import fit
    from paddysim.pem.model import PerceptionErrorModel
    from paddysim.pem.report import summary
    from perception.errors import InputError

    if not 0.0 < args.match_iou < 1.0:
        raise InputError(f"--match-iou must lie in (0, 1), got {args.match_iou}")
    data = fit(args.runs, min_iou=args.match_iou)
    model = PerceptionErrorModel(data, args.out)  # the file it writes loads back
    write_json_atomic(Path(args.out), data)
    print(summary(model))
    return 0


def report_main(args: argparse.Namespace) -> int:
    from paddysim.pem.model import PerceptionErrorModel
    from paddysim.pem.report import plot, summary

    model = PerceptionErrorModel.load(args.model)
    out = Path(args.out) if args.out else Path(args.model).with_suffix(".png")
    print(summary(model))
    print(f"  curves: {plot(model, out)}")
    return 0
