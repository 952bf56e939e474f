"""`paddysim label-audit`: how far the labels' boxes reach beyond what the image shows, and
whether a detector fits the labels or the bodies (see :mod:`paddysim.dataset.audit`).

``paddysim label-audit --images 300 --seed 5001 [--frames-per-episode 5] [--weights W.pt]
[--conf 0.3] [--set detector.KEY=VALUE] [--json OUT]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

from paddysim.commands.detector_options import add_detector_arguments
from perception.clitools import positive, seed
from perception.errors import InputError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``paddysim label-audit`` to the ``paddysim`` command line."""
    p = subparsers.add_parser(
        "label-audit",
        help="labels against their actors' pixels without fragments and thin parts; a "
             "detector's fit against each")
    p.add_argument("--images", type=positive(int), default=300, help="images to render (default 300)")
    p.add_argument("--seed", type=seed, default=5001,
                   help="dataset seed: the images are `paddysim dataset --seed`'s (default "
                        "5001, held-out-3's)")
    p.add_argument("--frames-per-episode", type=positive(int), default=5)
    add_detector_arguments(p, weights_required=False)
    p.add_argument("--json", dest="json_out", metavar="OUT", help="also write the JSON here")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Render, audit, print a table, write JSON if asked; 0 on success."""
    from paddysim.commands.detector_options import build_detect, detector_config
    from paddysim.dataset.audit import audit_rows, summarise
    from paddysim.dataset.generate import Settings
    from perception import CLASS_NAMES
    from perception.fileio import write_json_atomic

    if not 1 <= args.images <= 100_000:
        raise InputError(f"--images {args.images}: expected 1 to 100000")
    if not 1 <= args.frames_per_episode <= 1000:
        raise InputError(f"--frames-per-episode {args.frames_per_episode}: expected 1 to 1000")
    detector_config(args)  # bad flags before any rendering
    detect = build_detect(args) if args.weights else None
    settings = Settings(images=args.images, seed=args.seed,
                        frames_per_episode=args.frames_per_episode)
    summary = summarise(audit_rows(settings.jobs(), detect), CLASS_NAMES)
    for group, s in summary.items():
        if not s["n"]:
            continue
        line = (f"{group:14s} n {s['n']:4d}  label vs core: median {s['iou_label_core']['median']:.3f}"
                f" (< 0.9: {s['iou_label_core']['share_below_0.9']:.2f})  vs opened: median "
                f"{s['iou_label_opened']['median']:.3f} (< 0.9: "
                f"{s['iou_label_opened']['share_below_0.9']:.2f})")
        if "det_label" in s:
            line += "  detector matched: " + ", ".join(
                f"{k} {s['det_' + k]['mIoU_matched']}" for k in ("label", "core", "opened"))
        print(line)
    if args.json_out:
        write_json_atomic(Path(args.json_out), {
            "images": args.images, "seed": args.seed,
            "frames_per_episode": args.frames_per_episode, "weights": args.weights,
            "conf": args.conf, "settings": args.settings, "summary": summary})
    return 0
