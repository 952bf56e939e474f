"""`paddysim detection-area`: a REDA-style map of what a perception stack sees ahead of the
still machine (see :mod:`paddysim.hazard.detection_area`).

``paddysim detection-area [--out DIR] [--targets a,b,…] [--ahead 0:30] [--lateral -8:8]
[--cell 1] [--trials N] [--frames F] [--seed S] [--workers N] [--stop-zone M | --speed V
--reaction S --decel A] [--detector …] [--tracker …] [--set KEY=V] [--overwrite] [--quiet]``

Progress goes to stderr; the path of ``detection_area.json`` to stdout.
"""

from __future__ import annotations

import argparse
import math
import re

from paddysim.commands.options import add_perception_arguments
from perception.clitools import bounded, positive, seed
from perception.errors import InputError

_SPAN = re.compile(r"\s*(-?\d+(?:\.\d+)?)\s*:\s*(-?\d+(?:\.\d+)?)\s*")


def span(text: str) -> tuple[float, float]:
    """``A:B`` (metres) → ``(A, B)`` for ``--ahead`` and ``--lateral``."""
    m = _SPAN.fullmatch(text)
    if not m:
        raise argparse.ArgumentTypeError(f"expected FROM:TO in metres such as 0:30, got {text!r}")
    return float(m[1]), float(m[2])


def lateral(text: str) -> tuple[float, float]:
    """``--lateral``: ``W`` (metres to either side: ``-W:W``) or ``RIGHT:LEFT`` (given as
    ``--lateral=-8:8``: a leading minus would read as a flag)."""
    if _SPAN.fullmatch(text):
        return span(text)
    try:
        half = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected W (metres to either side) or RIGHT:LEFT such as --lateral=-8:8, "
            f"got {text!r}") from None
    if not math.isfinite(half) or half <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive half width, got {text!r}")
    return -half, half


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``paddysim detection-area`` to the ``paddysim`` command line."""
    from paddysim.hazard.targets import DEFAULT_TARGETS, PLACEMENTS, TARGETS

    p = subparsers.add_parser(
        "detection-area",
        help="map what the perception stack detects ahead of the still machine "
             "(per cell and target: detection probability, Wilson bound, time to a "
             "confirmed track, IoU, position error; heat maps and zone scores)")
    p.add_argument("--out", default=None,
                   help="output folder (default runs/detection-area-STAMP); must not exist "
                        "or be empty")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --out folder whole once the map is complete")
    p.add_argument("--targets", default=",".join(DEFAULT_TARGETS),
                   help=f"comma-separated test targets (default all but buffalo_grazing); "
                        f"known: {', '.join(TARGETS)}")
    p.add_argument("--ahead", type=span, default=(0.0, 30.0), metavar="NEAR:FAR",
                   help="metres ahead of the machine's front (default 0:30)")
    p.add_argument("--lateral", type=lateral, default=(-8.0, 8.0), metavar="W|RIGHT:LEFT",
                   help="metres from the centre line, left positive: W for -W:W, or "
                        "--lateral=RIGHT:LEFT (default 8, that is -8:8)")
    p.add_argument("--cell", type=positive(float), default=1.0, help="cell size, m (default 1)")
    p.add_argument("--trials", type=bounded(int, 1, 10000), default=4,
                   help="trials per cell and target (default 4)")
    p.add_argument("--frames", type=bounded(int, 1, 50), default=3,
                   help="frames a trial's sequence lasts at the camera's rate; detection is "
                        "scored on the first, the tracker runs over all (default 3: deep "
                        "SORT confirms a track on its third hit)")
    p.add_argument("--seed", type=seed, default=0, help="seed of every variation (default 0)")
    p.add_argument("--workers", type=bounded(int, 1, 64), default=2,
                   help="worker processes (default 2)")
    p.add_argument("--offset", type=bounded(float, 0.0, 0.5), default=0.3,
                   help="a trial's largest offset from its cell's centre, as a share of the "
                        "cell (default 0.3)")
    p.add_argument("--placement", choices=PLACEMENTS, default="free",
                   help="free, or snap each target across onto the nearest seedling row "
                        "(row) or the middle between two rows (between); the rows are "
                        "planted right of the machine")
    p.add_argument("--jitter", type=bounded(float, 0.0, 5.0), default=0.5,
                   help="camera pitch and roll jitter, RMS degrees (default 0.5)")
    p.add_argument("--min-iou", type=bounded(float, 0.05, 1.0), default=0.5,
                   help="IoU a detection or track needs to match a target (default 0.5)")
    p.add_argument("--stop-zone", type=positive(float), default=None, metavar="M",
                   help="stopping-zone length, m ahead of the front (default: from --speed, "
                        "--reaction and --decel)")
    p.add_argument("--speed", type=bounded(float, 0.0, 3.0), default=0.7,
                   help="machine speed for the stopping zone, m/s (default 0.7)")
    p.add_argument("--reaction", type=bounded(float, 0.0, 10.0), default=1.0,
                   help="reaction time for the stopping zone, s (default 1.0)")
    p.add_argument("--decel", type=bounded(float, 0.01, 20.0), default=0.5,
                   help="braking deceleration for the stopping zone, m/s² (default 0.5)")
    p.add_argument("--lane-half-width", type=positive(float), default=1.5,
                   help="half width of the lane the zones cover, m (default 1.5)")
    add_perception_arguments(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=main)


def _settings(args: argparse.Namespace):
    from paddysim.hazard.grid import Grid, StopZone, stopping_distance
    from paddysim.hazard.plan import Settings
    from paddysim.hazard.targets import parse_targets

    grid = Grid(tuple(args.ahead), tuple(args.lateral), float(args.cell))
    if grid.ahead[1] > 100.0 or max(map(abs, grid.lateral)) > 30.0:
        raise InputError(f"--ahead {grid.ahead[0]:g}:{grid.ahead[1]:g} / --lateral "
                         f"{grid.lateral[0]:g}:{grid.lateral[1]:g}: the map covers at most "
                         "100 m ahead and 30 m to either side.")
    if grid.size * args.trials > 2_000_000:
        raise InputError(f"{grid.size} cells x --trials {args.trials}: more than 2,000,000 "
                         "trials; choose a coarser --cell, a smaller area or fewer trials.")
    if args.stop_zone is not None:
        zone = StopZone(float(args.stop_zone), float(args.lane_half_width),
                        {"from": "--stop-zone"})
    else:
        length = stopping_distance(args.speed, args.reaction, args.decel)
        zone = StopZone(length, float(args.lane_half_width), {
            "from": "speed x reaction + speed^2 / (2 decel)", "speed_mps": args.speed,
            "reaction_s": args.reaction, "decel_mps2": args.decel})
    if not math.isfinite(zone.length) or zone.length <= 0:
        raise InputError("the stopping zone has no length: give --stop-zone M or a --speed "
                         "above 0.")
    settings = Settings(grid=grid, targets=parse_targets(args.targets), trials=args.trials,
                        frames=args.frames, seed=args.seed, offset=args.offset,
                        placement=args.placement, jitter_deg=args.jitter,
                        min_iou=args.min_iou)
    return settings, zone


def main(args: argparse.Namespace) -> int:
    from datetime import datetime
    from pathlib import Path

    from paddysim.commands.options import config_from_flags
    from paddysim.hazard import detection_area
    from paddysim.loop import pipeline
    from perception.fileio import check_out_dir

    settings, zone = _settings(args)
    config = config_from_flags(args)
    config["detector"]["threads"] = 1  # one core per worker process
    out = Path(args.out) if args.out else \
        Path("runs") / f"detection-area-{datetime.now().strftime('%Y%m%d-%H%M%S')}"
    check_out_dir(out, args.overwrite)
    # the stack is built here once, so that a bad plug-in or weights file fails before any
    # worker starts
    info = dict(pipeline.build(config, settings.seed).info)
    path = detection_area.run(settings, zone, config, info, out, overwrite=args.overwrite,
                              workers=args.workers, quiet=args.quiet)
    print(path)
    return 0
