"""`paddysim suite [--tag TAG] [--out DIR] [--junit FILE]`: scenarios with expectations.

Exit codes: 0 all expectations met, 1 an expectation failed (or a scenario crashed),
2 bad input.
"""

from __future__ import annotations

import argparse
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING

from paddysim.commands.options import add_perception_arguments, config_from_flags
from perception.errors import InputError

if TYPE_CHECKING:
    from paddysim.loop import runner


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("suite", help="run scenarios and check their expectations")
    p.add_argument("--tag", default="ci", help="scenarios carrying this tag (default ci)")
    p.add_argument("--scenarios", default=None,
                   help="comma-separated names or files instead of --tag")
    p.add_argument("--out", default=None,
                   help="output folder (default runs/suite-STAMP); must not exist or be empty")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --out folder whole once the suite is complete")
    p.add_argument("--junit", default=None, help="also write JUnit XML here")
    p.add_argument("--video", action="store_true", help="write videos (off by default)")
    add_perception_arguments(p)
    p.add_argument("--compare", default=None, metavar="KEY=v1,v2,...",
                   help="run the scenarios under each value of one --set key and write one "
                        "table scenario x setting (compare.md, compare.json)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=main)


def select(args: argparse.Namespace) -> list:
    from paddysim.scenario import available, load_scenario

    if args.scenarios:
        return [load_scenario(n.strip()) for n in args.scenarios.split(",") if n.strip()]
    chosen = [load_scenario(n) for n in available()]
    chosen = [s for s in chosen if args.tag in s.tags]
    if not chosen:
        raise InputError(f"no shipped scenario carries the tag {args.tag!r}")
    return chosen


def main(args: argparse.Namespace) -> int:
    from paddysim.evaluation import suite
    from paddysim.loop import runner
    from perception.fileio import check_out_dir, staged_dir

    scenarios = select(args)
    config = config_from_flags(args)
    if args.compare:  # bad input before any run
        from paddysim.evaluation.compare import parse_compare

        parse_compare(args.compare, config)
    out = check_out_dir(Path(args.out) if args.out else
                        Path("runs") / f"suite-{datetime.now().strftime('%Y%m%d-%H%M%S')}",
                        args.overwrite)
    options = runner.RunOptions(video=args.video, draw_gt=False, plots=True,
                                progress=False if args.quiet else None)
    if args.compare:
        return _compare(args, scenarios, out, config, options)
    with staged_dir(out, args.overwrite) as work:  # in place only when the suite is done
        results = suite.run_suite(scenarios, work, config, options)
        suite.write_outputs(results, work, _junit_path(args.junit, out, work))
        from paddysim.report import write_report_after

        write_report_after(work, out.name)  # staged: the pages arrive with the rest
    print(suite.table(results))
    fails = suite.failures(results)
    for line in fails:
        print(f"FAILED {line}")
    print(f"summary: {out / 'summary.md'}")
    return 1 if fails else 0


def _junit_path(junit: str | None, out: Path, work: Path) -> Path | None:
    """Where to write ``--junit``: inside the staging folder ``work`` when it lies in
    ``out`` (so it arrives with the rest), else where it was asked."""
    if junit is None:
        return None
    path, root = Path(junit).resolve(), out.resolve()
    return work / path.relative_to(root) if root in path.parents else Path(junit)


def _compare(args: argparse.Namespace, scenarios: list, out: Path, config: dict,
             options: runner.RunOptions) -> int:
    """``--compare``: exit 0, or 1 when a scenario crashed (expectations are reported in
    the per-setting summaries, not gated: they are the default tracker's)."""
    from paddysim.evaluation import compare
    from perception.fileio import staged_dir

    key, values = compare.parse_compare(args.compare, config)
    with staged_dir(out, args.overwrite) as work:
        data = compare.run_compare(scenarios, work, config, options, key, values)
        from paddysim.report import write_report_after

        write_report_after(work, out.name)
    print(compare.markdown(data))
    print(f"comparison: {out / 'compare.md'}")
    return 1 if any(t["errors"] for t in data["totals"]) else 0
