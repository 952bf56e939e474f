"""`paddysim detector-misses`: a detector's recall and box fit on a `paddysim dataset`
folder, per class and split by height, visibility, posture and truncation (see
:mod:`paddysim.dataset.misses`).

``paddysim detector-misses --weights W.pt --data DIR [--data DIR2] [--conf 0.3]
[--set detector.KEY=VALUE] [--json OUT]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

from paddysim.commands.detector_options import add_detector_arguments
from perception.errors import InputError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``paddysim detector-misses`` to the ``paddysim`` command line."""
    p = subparsers.add_parser(
        "detector-misses",
        help="where a detector misses on a paddysim dataset (by height, visibility, posture)")
    p.add_argument("--data", required=True, action="append",
                   help="a `paddysim dataset` folder; repeat to pool several")
    add_detector_arguments(p, weights_required=True)
    p.add_argument("--json", dest="json_out", metavar="OUT", help="also write the JSON here")
    p.set_defaults(func=run)


def _image(path: Path):
    import cv2

    img = cv2.imread(str(path))
    if img is None:
        raise InputError(f"{path}: not a readable image (named in its episode record).")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def run(args: argparse.Namespace) -> int:
    """Detect over every image, print a per-class table, write JSON if asked; 0 on success."""
    from paddysim.commands.detector_options import build_detect, detector_config
    from paddysim.dataset.misses import object_rows, read_records, summarise
    from perception import CLASS_NAMES
    from perception.fileio import write_json_atomic

    detector_config(args)  # bad flags before any reading
    records = [r for d in args.data for r in read_records(d)]
    detect = build_detect(args)
    summary = summarise(object_rows(records, lambda p: detect(_image(p))), CLASS_NAMES)
    for name, s in summary.items():
        print(f"{name}: n {s['n']} recall {s['recall']} matched {s['mIoU_matched']}")
        for group in ("by_height", "by_visibility", "by_posture"):
            cells = "  ".join(f"{k}: {v['recall']} / {v['mIoU_matched']} (n {v['n']})"
                              for k, v in s[group].items())
            print(f"  {group:13s} {cells}")
    if args.json_out:
        write_json_atomic(Path(args.json_out), {
            "weights": args.weights, "data": args.data, "conf": args.conf,
            "settings": args.settings,
            "images": len(records), "classes": summary})
    return 0
