"""`paddysim` command line: one module per sub-command under :mod:`paddysim.commands`.

Each module listed in ``_COMMAND_MODULES`` exposes ``register(subparsers)``, which adds its
sub-command(s) and sets ``func`` on them. Exit codes: 0 ok, 1 a check or expectation
failed, 2 bad input (a clear message, no traceback).
"""

from __future__ import annotations

import argparse
import importlib
import sys

from perception.clitools import run_cli

_COMMAND_MODULES = (
    "paddysim.commands.scenarios",
    "paddysim.commands.run",
    "paddysim.commands.score",
    "paddysim.commands.bench",
    "paddysim.commands.suite",
    "paddysim.commands.dataset",
    "paddysim.commands.eval_policy",
    "paddysim.commands.sweep",
    "paddysim.commands.detection_area",
    "paddysim.commands.benchmark",
    "paddysim.commands.pem",
    "paddysim.commands.train_policy",
    "paddysim.commands.misses",
    "paddysim.commands.audit",
    "paddysim.commands.settings",
    "paddysim.commands.results",
    "paddysim.commands.report",
)


class _Parser(argparse.ArgumentParser):
    """argparse exits with 2 on a bad flag already; keep its one-line message."""


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="paddysim", description="paddy-field obstacle-perception testbed")
    sub = parser.add_subparsers(dest="command", required=True)
    for name in _COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    return run_cli("paddysim", build_parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
