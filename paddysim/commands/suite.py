"""`paddysim suite [--tag TAG] [--out DIR] [--junit FILE]`: scenarios with expectations.

Exit codes: 0 all expectations met, 1 an expectation failed (or a scenario crashed),
2 bad input.
"""

from __future__ import annotations

import argparse
from datetime import datetime
from pathlib import Path

from paddysim import runner, suite
from paddysim.commands.options import add_perception_arguments, config_from_flags
from paddysim.scenario import available, load_scenario
from perception.errors import InputError


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("suite", help="run scenarios and check their expectations")
    p.add_argument("--tag", default="ci", help="scenarios carrying this tag (default ci)")
    p.add_argument("--scenarios", default=None,
                   help="comma-separated names or files instead of --tag")
    p.add_argument("--out", default=None, help="output folder (default runs/suite-STAMP)")
    p.add_argument("--junit", default=None, help="also write JUnit XML here")
    p.add_argument("--video", action="store_true", help="write videos (off by default)")
    add_perception_arguments(p)
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=main)


def select(args: argparse.Namespace) -> list:
    if args.scenarios:
        return [load_scenario(n.strip()) for n in args.scenarios.split(",") if n.strip()]
    chosen = [load_scenario(n) for n in available()]
    chosen = [s for s in chosen if args.tag in s.tags]
    if not chosen:
        raise InputError(f"no shipped scenario carries the tag {args.tag!r}")
    return chosen


def main(args: argparse.Namespace) -> int:
    scenarios = select(args)
    config = config_from_flags(args)
    out = Path(args.out) if args.out else \
        Path("runs") / f"suite-{datetime.now().strftime('%Y%m%d-%H%M%S')}"
    out.mkdir(parents=True, exist_ok=True)
    options = runner.RunOptions(video=args.video, draw_gt=False, plots=True,
                                progress=False if args.quiet else None)
    results = suite.run_suite(scenarios, out, config, options)
    suite.write_outputs(results, out, Path(args.junit) if args.junit else None)
    print(suite.table(results))
    fails = suite.failures(results)
    for line in fails:
        print(f"FAILED {line}")
    print(f"summary: {out / 'summary.md'}")
    return 1 if fails else 0
