"""`paddysim scenarios`: the shipped scenarios with their one-line descriptions."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("scenarios", help="list shipped scenarios")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from paddysim.scenario import available, load_scenario

    names = available()
    width = max((len(n) for n in names), default=0)
    for name in names:
        sc = load_scenario(name)
        tags = f"  [{', '.join(sc.tags)}]" if sc.tags else ""
        print(f"{name:<{width}}  {sc.description}{tags}")
    return 0
