"""`perception` command line: one sub-command per task, registered by each sub-package.

Each module in ``_COMMAND_MODULES`` exposes ``register(subparsers)``, which adds its
sub-commands and sets ``func`` on them. ``perception bench KIND`` dispatches to the
module's ``bench`` function listed in ``_BENCHMARKS``.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from perception.clitools import positive, run_cli

_COMMAND_MODULES = (
    "perception.detector.cli",
    "perception.tracking.cli",
    "perception.video_cli",
    "perception.detector.evaluate_cli",
    "perception.appearance.encoder_eval_cli",
)
_BENCHMARKS = {
    "detector": "perception.detector.bench",
    "encoder": "perception.appearance.bench",
    "tracker": "perception.tracking.bench",
    "train": "perception.detector.bench_train",
}


def _run_bench(args: argparse.Namespace) -> int:
    module = importlib.import_module(_BENCHMARKS[args.kind])
    return module.main(args)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="perception", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name in _COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    bench = sub.add_parser("bench", help="benchmarks that print JSON")
    bench.add_argument("kind", choices=sorted(_BENCHMARKS))
    bench.add_argument("--size", default="416",
                       help="detector input: side in px, or WIDTHxHEIGHT (512x384)")
    bench.add_argument("--json", dest="json_out", default=None, help="also write the JSON here")
    bench.add_argument("--repeats", type=int, default=None, help="timed repetitions")
    bench.add_argument("--crops", type=positive(int), default=None,
                       help="`bench encoder`: boxes per 640x480 frame (default 3)")
    bench.add_argument("--rounds", type=int, default=None,
                       help="`bench detector`, `bench encoder`: rounds of alternated timing "
                       "(default 5; the detector's ratio spread is over them)")
    bench.add_argument("--quick", action="store_true",
                       help="`bench detector`: few frames per round, no bf16 (a smoke run)")
    bench.add_argument("--weights", default=None, metavar="FILE",
                       help="`bench encoder`: an encoder.pt (default: the shipped one)")
    bench.add_argument("--config", default=None,
                       help="detector config for `bench train` (default yolov3-paddy-lite)")
    bench.set_defaults(func=_run_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    return run_cli("perception", parser, argv)


if __name__ == "__main__":
    sys.exit(main())
