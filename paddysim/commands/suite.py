"""Placeholder sub-command module (to be written)."""

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this module's sub-command to ``paddysim``."""
