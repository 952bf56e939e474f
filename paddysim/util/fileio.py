"""Atomic file writing (see :mod:`perception.fileio`, which both packages share), and the
temporary name of a file a run writes incrementally."""

from __future__ import annotations

import os
from pathlib import Path

from perception.fileio import atomic_path, write_bytes_atomic, write_json_atomic, write_text_atomic

__all__ = ["atomic_path", "temp_path_for", "write_bytes_atomic", "write_json_atomic",
           "write_text_atomic"]


def temp_path_for(path: str | os.PathLike) -> Path:
    """A temporary sibling name for a file written incrementally, renamed when done."""
    path = Path(path)
    return path.with_name(f".{path.name}.partial{path.suffix}")
