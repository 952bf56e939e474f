"""MOTChallenge text files: every reader and writer of the project, in one place.

Layouts (one box per line, frames from 1, top-left ``x, y`` and size ``w, h`` in pixels):

- ``gt``:     ``frame, id, x, y, w, h, active, class, visibility``
  (``active``, ``class`` and ``visibility`` may be missing: they read as 1, -1 and -1);
- ``tracks``: ``frame, id, x, y, w, h, conf, class, ...`` (``conf`` 1 and ``class`` -1 if
  missing); written as ``frame,id,x,y,w,h,1,-1,-1,-1`` with two decimals;
- ``dets``:   ``frame, -1, x, y, w, h, conf, class, x3d, y3d[, features…]`` (deep SORT's
  layout; ``class`` counts from 1, -1 when not known; columns from 11 on are appearance
  features). Written with two decimals for boxes, four for scores and nine significant
  digits for features (which a float32 reads back exactly).

Inside the code boxes are ``x1, y1, x2, y2`` (``xyxy``); :func:`xyxy_to_xywh` and
:func:`xywh_to_xyxy` convert. Classes inside the code count from 0 (0 person,
1 water_buffalo), in the files from 1.

Readers validate every field: a bad row raises :class:`perception.errors.InputError`
naming the file, line and field (a file over :data:`MAX_BYTES` or not UTF-8, a non-number,
a non-finite value, a frame that is not an integer from 1 to :data:`MAX_FRAME`, an id that
is not an integer from 0 to 2^63 - 1, a negative width or height, a class outside
:data:`GT_CLASSES` / :data:`HYP_CLASSES`, a ground-truth ``active`` flag other than 0 or 1
or a visibility outside 0..1 (-1: not given), frames out of order where order matters).
Frames and ids are read from their digits as integers, never through a float, so ids
2^53 and 2^53 + 1 stay two ids.
:func:`as_recorded` gives detections as a ``det.txt`` row reads back, so that a tracker fed
live and a tracker fed from the file see the same numbers (which is what makes a replay
reproduce ``tracks.txt`` byte for byte).
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from perception.columns import Columns
from perception.errors import InputError
from perception.yamlio import read_text_checked

Kind = Literal["gt", "tracks", "dets"]
_FIELDS = ("frame", "id", "x", "y", "w", "h", "conf", "class", "visibility")
_GT_FIELDS = ("frame", "id", "x", "y", "w", "h", "active", "class", "visibility")
DET_FIELDS = ("frame", "id", "x", "y", "w", "h", "conf", "class", "x3d", "y3d")


# ---------------------------------------------------------------- boxes
def xyxy_to_xywh(boxes: np.ndarray) -> np.ndarray:
    """``(N, 4)`` x1, y1, x2, y2 → ``(N, 4)`` float64 x, y, w, h (px)."""
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    out = b.copy()
    out[:, 2:] -= b[:, :2]
    return out


def xywh_to_xyxy(boxes: np.ndarray) -> np.ndarray:
    """``(N, 4)`` x, y, w, h → ``(N, 4)`` float64 x1, y1, x2, y2 (px)."""
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    out = b.copy()
    out[:, 2:] += b[:, :2]
    return out


# ---------------------------------------------------------------- writers
def _box_text(x1: float, y1: float, x2: float, y2: float) -> str:
    return f"{x1:.2f},{y1:.2f},{x2 - x1:.2f},{y2 - y1:.2f}"


def gt_line(frame: int, ident: int, box: Sequence[float], class_id: int,
            visibility: float) -> str:
    """``frame,id,x,y,w,h,1,class,visibility`` (``box`` xyxy px, ``class_id`` from 0)."""
    x1, y1, x2, y2 = (float(v) for v in box)
    return f"{frame},{ident},{_box_text(x1, y1, x2, y2)},1,{class_id + 1},{visibility:.4f}"


def detection_lines(frame: int, detections: np.ndarray,
                    features: np.ndarray | None = None) -> list[str]:
    """``det.txt`` lines of one frame.

    Args:
        frame: frame number, from 1.
        detections: ``(N, 6)`` x1, y1, x2, y2 (px), score, class (from 0; < 0 unknown).
        features: ``(N, D)`` appearance descriptors, or ``None``.
    """
    lines = []
    for k, d in enumerate(np.asarray(detections).reshape(-1, 6).tolist()):
        cls = int(d[5]) + 1 if d[5] >= 0 else -1
        row = f"{frame},-1,{_box_text(*d[:4])},{d[4]:.4f},{cls},-1,-1"
        if features is not None:
            row += "," + ",".join(f"{v:.9g}" for v in features[k].tolist())
        lines.append(row)
    return lines


def track_lines(frame: int, tracks: Iterable) -> list[str]:
    """``tracks.txt`` lines of one frame: ``frame,id,x,y,w,h,1,-1,-1,-1``; ``tracks`` are
    objects with ``track_id`` and an xyxy ``box`` (px)."""
    return [f"{frame},{t.track_id},{_box_text(*(float(v) for v in t.box))},1,-1,-1,-1"
            for t in tracks]


def format_hypotheses(rows: Iterable[tuple[int, int, float, float, float, float]]) -> str:
    """``frame,id,x,y,w,h,1,-1,-1,-1`` lines from xywh rows, two decimals (the reference's)."""
    return "".join(f"{int(f)},{int(i)},{x:.2f},{y:.2f},{w:.2f},{h:.2f},1,-1,-1,-1\n"
                   for f, i, x, y, w, h in rows)


def recorded_detections(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """Rows of a detection file ``(N, 10 + D)`` → (``(N, 6)`` float64 x1, y1, x2, y2,
    score, class from 0 (-1 unknown); ``(N, D)`` float32 features, or ``None`` if D = 0)."""
    rows = np.asarray(rows, dtype=np.float64)
    if rows.ndim != 2:  # a list of rows; none at all (a run with no detections) has 10 columns
        rows = rows.reshape(len(rows), -1) if rows.size else np.zeros((0, 10))
    dets = np.empty((len(rows), 6))
    dets[:, :4] = xywh_to_xyxy(rows[:, 2:6])
    dets[:, 4] = rows[:, 6]
    dets[:, 5] = np.where(rows[:, 7] >= 1, rows[:, 7] - 1, -1)
    feats = rows[:, 10:].astype(np.float32) if rows.shape[1] > 10 else None
    return dets, feats


def as_recorded(detections: np.ndarray, features: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray | None]:
    """Detections and features as their ``det.txt`` rows read back (see the module doc):
    ``(N, 6)`` float64 and ``(N, D)`` float32 (None without features). Features are not
    formatted here: nine significant digits give a float32 back exactly, so the float32
    cast is what the file reads back."""
    feats = None if features is None else np.asarray(features, dtype=np.float32)
    lines = detection_lines(1, detections)
    if not lines:
        return np.zeros((0, 6)), feats
    dets, _ = recorded_detections(np.array([[float(t) for t in line.split(",")]
                                            for line in lines]))
    return dets, feats


# ---------------------------------------------------------------- reading
MAX_FRAME = 10_000_000  # the largest frame number a file may name
MAX_ID = 2 ** 63 - 1  # ids are int64
MAX_BYTES = 1 << 29  # 512 MiB: the largest MOTChallenge text file read
GT_CLASSES = (-1, 0, *range(1, 13))  # MOTChallenge's classes 1-12; -1 and 0: not given
HYP_CLASSES = (-1, 0, 1, 2)  # detections and tracks: person, water_buffalo or not given
_EXACT = 2 ** 53  # floats are exact integers below this


def _tokens(text: str) -> list[str]:
    return [t.strip() for t in text.split(",")] if "," in text else text.split()


def _fail(source: str, line: int, field: str, column: int, value: object, want: str) -> None:
    raise InputError(
        f"{source}, line {line}: field '{field}' (column {column}) is {value!r}; expected {want}."
    )


def _field_name(names: Sequence[str], col: int) -> str:
    return names[col] if col < len(names) else f"feature {col - len(names) + 1}"


def _integer(token: str) -> int | None:
    """The integer a token writes (``7``, ``7.0``, ``7e0``), or None. Digits read as a Python
    int, so ids past 2^53 stay exact; a float spelling counts only below 2^53."""
    try:
        return int(token)
    except ValueError:
        pass
    try:
        value = float(token)
    except ValueError:
        return None
    if math.isfinite(value) and value == int(value) and abs(value) < _EXACT:
        return int(value)
    return None


_FRAME_WANT = f"an integer frame number from 1 to {MAX_FRAME}"
_ID_WANT = "an integer id from 0 to 2^63 - 1"


def _parse_text(path: Path, what: str, names: Sequence[str], width: int | None,
                exact_ids: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(N, W)`` float matrix (NaN where a short row lacks a column), ``(N,)`` line numbers
    and ``(N, 2)`` int64 frame and id, read from their digits (the id only when
    ``exact_ids``; else a copy of the float column). ``width`` None: every column, all rows
    as wide as the first."""
    text = read_text_checked(path, what, MAX_BYTES)
    rows, lines, ints, need = [], [], [], 10 if width is None else 6
    for number, raw in enumerate(text.splitlines(), start=1):
        stripped = raw.strip()
        if not stripped or stripped.startswith("#"):
            continue
        toks = _tokens(stripped)
        if width is None and rows and len(toks) != len(rows[0]):
            raise InputError(f"{path}, line {number}: {len(toks)} fields but the first row has "
                             f"{len(rows[0])}; every row needs the same number "
                             "(10 + feature dimension).")
        toks = toks if width is None else toks[:width]
        if len(toks) < need:
            raise InputError(f"{path}, line {number}: {len(toks)} fields; a MOTChallenge {what} "
                             f"row needs at least {need} ({', '.join(names[:need])}).")
        values = [math.nan] * (len(toks) if width is None else width)
        for col, tok in enumerate(toks):
            try:
                values[col] = float(tok)
            except ValueError:
                _fail(str(path), number, _field_name(names, col), col + 1, tok, "a number")
            if not math.isfinite(values[col]):
                _fail(str(path), number, _field_name(names, col), col + 1, tok,
                      "a finite number")
        frame = _integer(toks[0])
        if frame is None or not 1 <= frame <= MAX_FRAME:
            _fail(str(path), number, names[0], 1, frame if frame is not None else toks[0],
                  _FRAME_WANT)
        ident = 0
        if exact_ids:
            ident = _integer(toks[1])
            if ident is None or not 0 <= ident <= MAX_ID:
                _fail(str(path), number, names[1], 2, ident if ident is not None else toks[1],
                      _ID_WANT)
        rows.append(values)
        lines.append(number)
        ints.append((frame, ident))
    matrix = np.array(rows, dtype=float).reshape(len(rows), -1 if rows else (width or 10))
    return (matrix, np.array(lines, dtype=np.int64),
            np.array(ints, dtype=np.int64).reshape(-1, 2))


def _check_boxes(m: np.ndarray, lines: np.ndarray, names: Sequence[str], source: str,
                 kind: Kind) -> None:
    """The rules every kind shares: frame, id, box, class (and, for ``dets``, the
    features); ``gt`` also its active flag and visibility."""

    def check(col: int, bad: np.ndarray, want: str) -> None:
        if bad.any():
            i = int(np.argmax(bad))
            value = m[i, col]
            shown = int(value) if np.isfinite(value) and value == int(value) else float(value)
            _fail(source, int(lines[i]), _field_name(names, col), col + 1, shown, want)

    def integral(col: int) -> np.ndarray:
        return ~np.isfinite(m[:, col]) | (m[:, col] != np.round(m[:, col]))

    given = ~np.isnan(m)
    check(0, integral(0) | (m[:, 0] < 1) | (m[:, 0] > MAX_FRAME), _FRAME_WANT)
    if kind != "dets":
        check(1, integral(1) | (m[:, 1] < 0) | (m[:, 1] > MAX_ID), _ID_WANT)
    for col in (2, 3):
        check(col, ~np.isfinite(m[:, col]), "a finite number of pixels")
    for col in (4, 5):
        check(col, ~np.isfinite(m[:, col]) | (m[:, col] < 0), "a finite size >= 0 in pixels")
    if kind == "gt":
        check(6, given[:, 6] & ~np.isin(m[:, 6], (0, 1)), "an active flag 0 or 1")
        classes, named = GT_CLASSES, "1 person, 2 water_buffalo, 3-12 MOTChallenge's others"
    else:
        check(6, given[:, 6] & ~np.isfinite(m[:, 6]), "a finite confidence")
        classes, named = HYP_CLASSES, "1 person, 2 water_buffalo"
    check(7, given[:, 7] & ~np.isin(m[:, 7], classes),
          f"an integer class ({named}; -1 or 0 when not given)")
    if kind == "gt" and m.shape[1] > 8:
        check(8, given[:, 8] & ~((m[:, 8] == -1) | ((m[:, 8] >= 0) & (m[:, 8] <= 1))),
              "a visible fraction from 0 to 1 (-1 when not given)")
        first = 9
    else:
        first = 8
    for col in range(first, m.shape[1]):
        check(col, given[:, col] & ~np.isfinite(m[:, col]), "a finite number")


@dataclass(frozen=True)
class MotRows(Columns):
    """The rows of one MOTChallenge file as arrays (``N`` rows, file order).

    Attributes:
        source: file path (or ``"<array>"``) for messages.
        frame: ``(N,)`` int frame numbers, from 1.
        id: ``(N,)`` int object / track ids (-1 for detections).
        box: ``(N, 4)`` float ``x, y, w, h`` in px, top-left corner.
        conf: ``(N,)`` float confidence (1 for ground truth).
        cls: ``(N,)`` int class, 1 person, 2 water_buffalo, -1 not given.
        active: ``(N,)`` int, 0 marks a GT row not to be scored (1 for hypotheses).
        visibility: ``(N,)`` float visible fraction in ``[0, 1]``, -1 not given.
        line: ``(N,)`` int 1-based line (or row) number in the source.
    """

    source: str
    frame: np.ndarray
    id: np.ndarray
    box: np.ndarray
    conf: np.ndarray
    cls: np.ndarray
    active: np.ndarray
    visibility: np.ndarray
    line: np.ndarray


def _validate(matrix: np.ndarray, lines: np.ndarray, kind: Kind, source: str,
              ids: np.ndarray | None = None) -> MotRows:
    """Check ``matrix`` and pack it; ``ids`` (``(N,)`` int64, read from the digits) wins
    over the float id column, which cannot tell ids past 2^53 apart."""
    m = matrix
    _check_boxes(m, lines, _GT_FIELDS if kind == "gt" else _FIELDS, source, kind)
    given = ~np.isnan(m)
    n = len(m)
    col6 = np.where(given[:, 6], m[:, 6], 1.0)
    if kind == "dets":
        ids = np.full(n, -1, dtype=np.int64)
    elif ids is None:
        ids = m[:, 1].astype(np.int64)
    rows = MotRows(
        source=source,
        frame=m[:, 0].astype(np.int64),
        id=ids,
        box=m[:, 2:6].copy(),
        conf=np.ones(n) if kind == "gt" else col6,
        cls=np.where(given[:, 7], m[:, 7], -1).astype(np.int64),
        active=col6.astype(np.int64) if kind == "gt" else np.ones(n, dtype=np.int64),
        visibility=np.where(given[:, 8], m[:, 8], -1.0),
        line=lines,
    )
    if kind != "dets":
        _check_unique_ids(rows)
    return rows


def _check_unique_ids(rows: MotRows) -> None:
    order = np.lexsort((rows.id, rows.frame))
    f, i = rows.frame[order], rows.id[order]
    dup = np.nonzero((f[1:] == f[:-1]) & (i[1:] == i[:-1]))[0]
    if len(dup):
        a, b = rows.line[order[dup[0]]], rows.line[order[dup[0] + 1]]
        raise InputError(
            f"{rows.source}, line {max(a, b)}: id {i[dup[0]]} occurs twice in frame {f[dup[0]]} "
            f"(also on line {min(a, b)}); an id may hold one box per frame."
        )


def read_mot(path: str | os.PathLike, kind: Kind) -> MotRows:
    """Read a MOTChallenge ``gt``, ``tracks`` or ``dets`` text file (see the module doc)."""
    names = _GT_FIELDS if kind == "gt" else _FIELDS
    matrix, lines, ints = _parse_text(Path(path), kind, names, 9, exact_ids=kind != "dets")
    return _validate(matrix, lines, kind, str(path), ints[:, 1])


def rows_from_array(array: np.ndarray, kind: Kind, source: str = "<array>") -> MotRows:
    """Rows from an ``(N, >=6)`` float array laid out like the file; row ``i`` reads as
    line ``i+1``. Missing trailing columns may be NaN or absent, as in a short file row."""
    a = np.asarray(array, dtype=float)
    if a.size == 0:
        a = np.zeros((0, 9))
    if a.ndim != 2 or a.shape[1] < 6:
        raise InputError(f"{source}: {kind} rows must be an (N, >=6) array, got shape {a.shape}.")
    matrix = np.full((a.shape[0], 9), np.nan)
    matrix[:, : min(9, a.shape[1])] = a[:, :9]
    return _validate(matrix, np.arange(1, len(a) + 1), kind, source)


def read_gt(path: str | os.PathLike) -> MotRows:
    """Ground truth ``frame, id, x, y, w, h, active, class, visibility``."""
    return read_mot(path, "gt")


def read_tracks(path: str | os.PathLike) -> MotRows:
    """Tracker hypotheses ``frame, id, x, y, w, h, conf, class, ...``."""
    return read_mot(path, "tracks")


def read_dets(path: str | os.PathLike) -> MotRows:
    """Detections ``frame, -1, x, y, w, h, conf, class, ...`` (features ignored)."""
    return read_mot(path, "dets")


def read_detections(path: str | os.PathLike) -> np.ndarray:
    """A detection file with its features (comma text or ``.npy``) → ``(rows, 10 + D)``
    float64, frames ascending.

    Raises:
        InputError: unreadable file, fewer than 10 or unequal column counts, a non-numeric or
            non-finite field, a frame that is not an integer from 1, a negative width or
            height, or frames out of order.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such detection file.")
    if path.suffix == ".npy":
        try:
            data = np.load(path, allow_pickle=False)
        except (ValueError, OSError) as err:
            raise InputError(f"{path}: not a readable .npy array ({err}).") from None
        if data.ndim != 2 or data.shape[1] < 10 or not np.issubdtype(data.dtype, np.number):
            raise InputError(f"{path}: expected a numeric 2-D array with at least 10 columns "
                             f"(frame,id,x,y,w,h,conf,x,y,z[,features...]), got shape "
                             f"{data.shape} of {data.dtype}.")
        data, lines = data.astype(np.float64), np.arange(1, len(data) + 1)
        bad = np.argwhere(~np.isfinite(data))
        if len(bad):
            r, c = bad[0]
            _fail(str(path), int(r + 1), _field_name(DET_FIELDS, int(c)), int(c + 1),
                  float(data[r, c]), "a finite number")
    else:
        data, lines, _ = _parse_text(path, "detection", DET_FIELDS, None)
    _check_boxes(data, lines, DET_FIELDS, str(path), "dets")
    back = np.flatnonzero(np.diff(data[:, 0]) < 0)
    if len(back):
        k = back[0] + 1
        raise InputError(f"{path}, line {lines[k]}: field 'frame' (column 1): frame "
                         f"{int(data[k, 0])} comes after frame {int(data[k - 1, 0])}; rows must "
                         "be sorted by frame.")
    return data


def read_hypotheses(path: str | os.PathLike) -> np.ndarray:
    """``(rows, 10)`` float64 of a hypothesis file, checked as :func:`read_tracks` checks it
    (columns a short row lacks read as -1)."""
    names = (*_FIELDS, "z")
    matrix, lines, ints = _parse_text(Path(path), "tracks", names, 10, exact_ids=True)
    _validate(matrix[:, :9], lines, "tracks", str(path), ints[:, 1])
    return np.where(np.isnan(matrix), -1.0, matrix)
