"""MOTChallenge detection files in (deep SORT's layout) and hypothesis files out.

Detections: comma-separated text or ``.npy``, one row per box:
``frame, id, x, y, w, h, conf, x, y, z`` then any number of feature columns (frames from 1,
top-left x, y and size in px). Hypotheses: ``frame,id,x,y,w,h,1,-1,-1,-1`` with two
decimals. Bad files raise :class:`perception.errors.InputError` naming file, line and field;
outputs are written to a temporary file and renamed, so a failed run loses nothing.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from perception.errors import InputError
from perception.fileio import write_text_atomic

FIELDS = ("frame", "id", "x", "y", "w", "h", "conf", "x3d", "y3d", "z3d")


def read_detections(path: str | os.PathLike) -> np.ndarray:
    """Read a detection file into a ``(rows, 10 + D)`` float64 array, frames ascending.

    Raises:
        InputError: unreadable file, wrong column count, a non-numeric or non-finite field,
            a non-integer or non-positive frame, or frames out of order.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such detection file.")
    if path.suffix == ".npy":
        try:
            data = np.load(path, allow_pickle=False)
        except (ValueError, OSError) as err:
            raise InputError(f"{path}: not a readable .npy array ({err}).") from None
        if data.ndim != 2 or data.shape[1] < 10:
            raise InputError(
                f"{path}: expected a 2-D array with at least 10 columns "
                f"(frame,id,x,y,w,h,conf,x,y,z[,features...]), got shape {data.shape}."
            )
        if not np.issubdtype(data.dtype, np.number):
            raise InputError(f"{path}: array dtype {data.dtype} is not numeric.")
        data = data.astype(np.float64)
        bad = np.argwhere(~np.isfinite(data))
        if len(bad):
            r, c = bad[0]
            raise InputError(f"{path}: row {r + 1}, {_field(c)}: value is not finite.")
        _check_frames(path, data[:, 0], np.arange(1, len(data) + 1))
        return data
    return _read_text(path)


def _field(col: int) -> str:
    name = FIELDS[col] if col < len(FIELDS) else f"feature {col - len(FIELDS) + 1}"
    return f"column {col + 1} ({name})"


def _read_text(path: Path) -> np.ndarray:
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"{path}: cannot read the detection file ({err}).") from None
    rows, lines, width = [], [], None
    for lineno, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        parts = line.split(",")
        if width is None:
            width = len(parts)
            if width < 10:
                raise InputError(
                    f"{path}: line {lineno} has {width} columns; a detection row needs at "
                    f"least 10 (frame,id,x,y,w,h,conf,x,y,z) followed by feature columns."
                )
        elif len(parts) != width:
            raise InputError(
                f"{path}: line {lineno} has {len(parts)} columns but the first row has "
                f"{width}; every row needs the same number (10 + feature dimension)."
            )
        values = []
        for col, part in enumerate(parts):
            try:
                v = float(part)
            except ValueError:
                raise InputError(
                    f"{path}: line {lineno}, {_field(col)}: {part.strip()!r} is not a number."
                ) from None
            if not np.isfinite(v):
                raise InputError(f"{path}: line {lineno}, {_field(col)}: value is not finite.")
            values.append(v)
        rows.append(values)
        lines.append(lineno)
    data = np.array(rows, dtype=np.float64).reshape(-1, width or 10)
    _check_frames(path, data[:, 0], np.array(lines))
    return data


def _check_frames(path: Path, frames: np.ndarray, lines: np.ndarray) -> None:
    what = "line" if path.suffix != ".npy" else "row"
    bad = np.flatnonzero((frames != np.round(frames)) | (frames < 1))
    if len(bad):
        k = bad[0]
        raise InputError(
            f"{path}: {what} {lines[k]}, column 1 (frame): {frames[k]:g} is not a frame "
            f"number (integers from 1)."
        )
    back = np.flatnonzero(np.diff(frames) < 0)
    if len(back):
        k = back[0] + 1
        raise InputError(
            f"{path}: {what} {lines[k]}, column 1 (frame): frame {int(frames[k])} comes after "
            f"frame {int(frames[k - 1])}; rows must be sorted by frame."
        )


atomic_write_text = write_text_atomic  # the name this package's modules use


def format_hypotheses(rows: Iterable[tuple[int, int, float, float, float, float]]) -> str:
    """``frame,id,x,y,w,h,1,-1,-1,-1`` lines, two decimals, as the reference writes them."""
    return "".join(
        f"{int(f)},{int(i)},{x:.2f},{y:.2f},{w:.2f},{h:.2f},1,-1,-1,-1\n"
        for f, i, x, y, w, h in rows
    )


def read_hypotheses(path: str | os.PathLike) -> np.ndarray:
    """``(rows, 10)`` float64 of a hypothesis file written by :func:`format_hypotheses`."""
    text = Path(path).read_text()
    if not text.strip():
        return np.zeros((0, 10))
    return np.loadtxt(path, delimiter=",", ndmin=2)
