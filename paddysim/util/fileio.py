"""Atomic file and folder writing: :mod:`perception.fileio`, which both packages share."""

from __future__ import annotations

from perception.fileio import (
    atomic_path,
    check_out_dir,
    staged_dir,
    write_bytes_atomic,
    write_json_atomic,
    write_text_atomic,
)

__all__ = ["atomic_path", "check_out_dir", "staged_dir", "write_bytes_atomic",
           "write_json_atomic", "write_text_atomic"]
