"""`paddysim dataset --images N --out DIR …`: randomised synthetic training data.

Writes ``DIR/images/<stem>.jpg``, YOLO ``DIR/labels/<stem>.txt``, Pascal VOC
``DIR/voc/<stem>.xml``, COCO ``DIR/coco.json``, ``DIR/dataset.yaml`` and, with
``--crops``, ``DIR/crops/<identity>/<n>.jpg`` (see :mod:`paddysim.dataset`). A killed
run resumes when started again with the same flags.
"""

from __future__ import annotations

import argparse
import re

from perception.clitools import positive, seed
from perception.errors import InputError

MAX_IMAGES = 10_000_000


def _size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"(\d+)[xX](\d+)", text.strip())
    if not m or not (32 <= int(m[1]) <= 4096 and 32 <= int(m[2]) <= 4096):
        raise InputError(f"--size expects WxH with sides 32..4096, such as 640x480 or "
                         f"416x416, got {text!r}")
    return int(m[1]), int(m[2])


def _formats(text: str) -> tuple[str, ...]:
    from paddysim.dataset.generate import FORMATS

    items = [f.strip().lower() for f in text.split(",") if f.strip()]
    bad = [f for f in items if f not in FORMATS]
    if bad or not items:
        raise InputError(f"--format expects a comma-separated list of {', '.join(FORMATS)}, "
                         f"got {text!r}")
    return tuple(f for f in FORMATS if f in items)  # canonical order


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``paddysim dataset`` to the ``paddysim`` command line."""
    p = subparsers.add_parser("dataset", help="render randomised training data (YOLO, VOC, "
                              "COCO labels; crops for the appearance encoder)")
    p.add_argument("--images", type=positive(int), required=True, help="number of images")
    p.add_argument("--out", required=True, help="output folder (resumed if it holds a "
                   "partial dataset made with the same flags)")
    p.add_argument("--seed", type=seed, default=0, help="generation seed (default 0)")
    p.add_argument("--workers", type=positive(int), default=1, help="worker processes (default 1)")
    p.add_argument("--format", default="yolo,voc,coco",
                   help="label formats, comma-separated: yolo,voc,coco (default all)")
    p.add_argument("--crops", action="store_true",
                   help="also write identity-labelled crops under DIR/crops/")
    p.add_argument("--lookalikes", action="store_true",
                   help="3-5 actors per episode, those of a class in one outfit or coat "
                        "(identity crops for training and testing re-identification)")
    p.add_argument("--size", default="640x480", help="image size WxH (default 640x480)")
    p.add_argument("--frames-per-episode", type=positive(int), default=10,
                   help="frames rendered from each randomised scene (default 10)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from paddysim.dataset.generate import Settings, generate

    if not 1 <= args.images <= MAX_IMAGES:
        raise InputError(f"--images must be between 1 and {MAX_IMAGES}, got {args.images}")
    if args.seed < 0:
        raise InputError(f"--seed must be 0 or more, got {args.seed}")
    if not 1 <= args.workers <= 64:
        raise InputError(f"--workers must be between 1 and 64, got {args.workers}")
    if not 1 <= args.frames_per_episode <= 1000:
        raise InputError("--frames-per-episode must be between 1 and 1000, got "
                         f"{args.frames_per_episode}")
    width, height = _size(args.size)
    settings = Settings(images=args.images, seed=args.seed, width=width, height=height,
                        formats=_formats(args.format), crops=args.crops,
                        frames_per_episode=args.frames_per_episode,
                        lookalikes=args.lookalikes)
    result = generate(args.out, settings, workers=args.workers, quiet=args.quiet)
    if not args.quiet:
        print(f"dataset: {args.out}")
        print(f"  {result.images} images ({result.rendered} rendered now in "
              f"{result.seconds:.1f} s, {result.images_per_second:.1f} images/s)")
    return 0
