"""Sub-commands of this package (placeholder until written)."""

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this package's sub-commands to ``perception``."""
