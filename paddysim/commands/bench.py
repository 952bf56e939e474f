"""`paddysim bench sim|loop|env|sweep|startup [--json OUT]`: benchmarks that print JSON."""

from __future__ import annotations

import argparse
import importlib

from perception.clitools import positive

BENCHMARKS = {
    "sim": "paddysim.bench.sim",
    "env": "paddysim.bench.env",
    "loop": "paddysim.bench.loop",
    "sweep": "paddysim.bench.sweep",
    "startup": "paddysim.bench.startup",
}


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("bench", help="benchmarks that print JSON")
    p.add_argument("kind", choices=sorted(BENCHMARKS))
    p.add_argument("--json", dest="json_out", default=None, help="also write the JSON here")
    p.add_argument("--repeats", type=positive(int), default=None, help="timed repetitions")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    return importlib.import_module(BENCHMARKS[args.kind]).main(args)
