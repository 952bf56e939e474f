"""`paddysim report DIR`: (re)make DIR/report.html for a run, suite, benchmark or
detection-area folder (see :mod:`paddysim.report`)."""

from __future__ import annotations

import argparse

from perception.clitools import lazy


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "report", help="write DIR/report.html, one self-contained page (no network) of a "
                       "run, suite, benchmark or detection-area folder")
    p.add_argument("dir", metavar="DIR", help="the output folder")
    p.set_defaults(func=lazy("paddysim.commands.report", "run"))


def run(args: argparse.Namespace) -> int:
    from paddysim.report import write_report

    print(write_report(args.dir))
    return 0
