"""`paddysim sweep --scenarios A,B --seeds 0-99 [--set key=v1,v2]… --out DIR`: a grid of
closed-loop runs, one row each in DIR/results.csv, aggregated in DIR/summary.md.

Every combination of scenario × seed × the ``--set`` values is one run (no video unless
``--video``), its report.json kept in DIR/runs/<key>/. Running the same command again
skips the runs already in results.csv with status ok and retries the failed ones.
Each run uses one thread (detector.threads and encoder.threads default to 1 here; the
runs are the parallelism), ``--workers`` runs at a time.
Exit codes: 0 every run finished ok (now or earlier), 1 some run failed (each is recorded
with its error; the others still ran), 2 bad input (nothing ran).
"""

from __future__ import annotations

import argparse
import os

from paddysim.commands.options import add_scoring_arguments, positive
from perception.errors import InputError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``paddysim sweep``."""
    # the module's doc is the command's: one text for readers of the code and of --help
    details = __doc__.split("\n\n", 1)[1].replace("``", "`")
    p = subparsers.add_parser("sweep", description=details,
                              help="a grid of runs (scenarios × seeds × settings) into one table")
    p.add_argument("--scenarios", default=None, metavar="A,B",
                   help="shipped scenario names or scenario files, comma-separated")
    p.add_argument("--replay", nargs="+", default=[], metavar="RUN_DIR",
                   help="recorded run folders instead of --scenarios: sweep tracker settings "
                        "(--set tracker.…) over their det.txt, no rendering; a folder that "
                        "is not a run (a suite's --out, a sweep's with --keep-files) gives "
                        "every recorded run under it")
    p.add_argument("--seeds", default=None, metavar="0-99",
                   help="seeds: a range A-B, a list 0,3,5, or both (default: each "
                        "scenario's own seed)")
    p.add_argument("--set", dest="settings", action="append", default=[],
                   metavar="KEY=V1,V2",
                   help="a perception setting and its values, e.g. tracker.max_age=15,30 "
                        "(repeat for a cartesian product); the detector is "
                        "detector.kind=yolo|oracle")
    p.add_argument("--frames", type=positive(int), default=None,
                   help="camera frames per run (default: the scenario's duration)")
    p.add_argument("--backend", choices=["local", "ray"], default="local",
                   help="local process pool (default) or Ray tasks")
    p.add_argument("--workers", type=positive(int), default=None,
                   help="runs at a time (default: the core count; with --address: no cap)")
    p.add_argument("--address", default=None,
                   help="Ray cluster to join (e.g. auto or HOST:6379); default: a local Ray")
    p.add_argument("--out", required=True, help="sweep folder (results.csv, summary.md, runs/)")
    p.add_argument("--timeout", type=positive(float), default=None,
                   help="seconds after which a run is killed and recorded failed (local)")
    p.add_argument("--video", action="store_true", help="also write each run's video.mp4")
    p.add_argument("--keep-files", action="store_true",
                   help="keep each run's gt/det/tracks files, not only report.json")
    add_scoring_arguments(p)
    p.add_argument("--dry-run", action="store_true", help="list the runs and exit")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from paddysim.sweep import make_backend, make_plan, run_sweep
    from paddysim.sweep.plan import split_names

    if not args.scenarios and not args.replay:
        raise InputError("give --scenarios A,B (or --replay RUN_DIR… for recorded runs)")
    plan = make_plan(split_names(args.scenarios or ""), args.out, seeds=args.seeds,
                     settings=args.settings, frames=args.frames,
                     min_visibility=args.min_visibility, min_height=args.min_height,
                     video=args.video, keep_files=args.keep_files, replay=args.replay)
    workers = args.workers
    if workers is None and not (args.backend == "ray" and args.address):
        workers = os.cpu_count() or 1
    backend = make_backend(args.backend, workers, args.address, args.timeout)
    if args.dry_run:
        for spec in plan.specs:
            extra = " ".join(f"{k}={v}" for k, v in spec.settings.items())
            print(f"{spec.key}  {spec.scenario} seed {spec.seed} {extra}".rstrip())
        print(f"{len(plan.specs)} runs")
        return 0
    if not plan.specs:
        raise InputError("the grid is empty")
    outcome = run_sweep(plan, backend, progress=False if args.quiet else None)
    print(f"sweep {args.out}: {outcome.total} runs — {outcome.ok} ran ok, "
          f"{outcome.failed} failed, {outcome.skipped} already done — "
          f"{outcome.wall_s:.1f} s on {backend.name} ({workers or 'cluster'} workers)")
    print(f"  results: {outcome.csv}" + (f", {outcome.parquet}" if outcome.parquet else ""))
    if outcome.summary:
        print(f"  summary: {outcome.summary}")
    if outcome.failed:
        print(f"  {outcome.failed} runs failed: see the error column of results.csv")
    return outcome.exit_code
