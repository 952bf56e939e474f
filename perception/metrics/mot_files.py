"""MOTChallenge text files: ground truth, tracker hypotheses and detections.

Layouts (one box per line, comma- or whitespace-separated, frames from 1, top-left ``x, y``
and size ``w, h`` in pixels):

- ``gt``:     ``frame, id, x, y, w, h, active, class, visibility``
  (``active``, ``class`` and ``visibility`` may be missing: they read as 1, -1 and -1);
- ``tracks``: ``frame, id, x, y, w, h, conf, class, ...`` (``conf`` 1 and ``class`` -1 if missing);
- ``dets``:   ``frame, -1, x, y, w, h, conf, class, ...`` (the id column is ignored; columns
  from 11 on, appearance features, are ignored too).

A bad row raises :class:`perception.errors.InputError` naming the file, line and field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from perception.errors import InputError

Kind = Literal["gt", "tracks", "dets"]
_FIELDS = ("frame", "id", "x", "y", "w", "h", "conf", "class", "visibility")
_GT_FIELDS = ("frame", "id", "x", "y", "w", "h", "active", "class", "visibility")


@dataclass(frozen=True)
class MotRows:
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

    def __len__(self) -> int:
        return len(self.frame)

    def select(self, mask: np.ndarray) -> MotRows:
        """The rows where the ``(N,)`` bool (or index) ``mask`` selects."""
        return MotRows(self.source, *(getattr(self, f)[mask] for f in
                                      ("frame", "id", "box", "conf", "cls", "active",
                                       "visibility", "line")))


def _fail(source: str, line: int, field: str, column: int, value: object, want: str) -> None:
    raise InputError(
        f"{source}, line {line}: field '{field}' (column {column}) is {value!r}; expected {want}."
    )


def _tokens(text: str) -> list[str]:
    return [t.strip() for t in text.split(",")] if "," in text else text.split()


def _parse_text(path: Path, kind: Kind) -> tuple[np.ndarray, np.ndarray]:
    """``(N, 9)`` float matrix (NaN where a column is missing) and ``(N,)`` line numbers."""
    names = _GT_FIELDS if kind == "gt" else _FIELDS
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no such {kind} file.") from None
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"{path}: cannot read this {kind} file ({err}).") from None
    rows, lines = [], []
    for number, raw in enumerate(text.splitlines(), start=1):
        stripped = raw.strip()
        if not stripped or stripped.startswith("#"):
            continue
        toks = _tokens(stripped)[:9]
        if len(toks) < 6:
            raise InputError(
                f"{path}, line {number}: {len(toks)} fields; a MOTChallenge {kind} row needs at "
                f"least 6 ({', '.join(names[:6])})."
            )
        values = [math.nan] * 9
        for col, tok in enumerate(toks):
            try:
                values[col] = float(tok)
            except ValueError:
                _fail(str(path), number, names[col], col + 1, tok, "a number")
        rows.append(values)
        lines.append(number)
    matrix = np.array(rows, dtype=float).reshape(-1, 9)
    return matrix, np.array(lines, dtype=np.int64)


def _validate(matrix: np.ndarray, lines: np.ndarray, kind: Kind, source: str) -> MotRows:
    names = _GT_FIELDS if kind == "gt" else _FIELDS
    m = matrix

    def check(col: int, bad: np.ndarray, want: str) -> None:
        if bad.any():
            i = int(np.argmax(bad))
            value = m[i, col]
            shown = int(value) if np.isfinite(value) and value == int(value) else float(value)
            _fail(source, int(lines[i]), names[col], col + 1, shown, want)

    def integral(col: int) -> np.ndarray:
        return ~np.isfinite(m[:, col]) | (m[:, col] != np.round(m[:, col]))

    check(0, integral(0) | (m[:, 0] < 1), "an integer frame number >= 1")
    if kind != "dets":
        check(1, integral(1) | (m[:, 1] < 0), "an integer id >= 0")
    for col in (2, 3):
        check(col, ~np.isfinite(m[:, col]), "a finite number of pixels")
    for col in (4, 5):
        check(col, ~np.isfinite(m[:, col]) | (m[:, col] < 0), "a finite size >= 0 in pixels")
    given = ~np.isnan(m)
    if kind == "gt":
        check(6, given[:, 6] & integral(6), "an integer active flag (0 or 1)")
    else:
        check(6, given[:, 6] & ~np.isfinite(m[:, 6]), "a finite confidence")
    check(7, given[:, 7] & integral(7), "an integer class (1 person, 2 water_buffalo, -1 none)")
    check(8, given[:, 8] & ~np.isfinite(m[:, 8]), "a finite visibility (0..1, -1 none)")

    n = len(m)
    frame = m[:, 0].astype(np.int64)
    ids = m[:, 1].astype(np.int64) if kind != "dets" else np.full(n, -1, dtype=np.int64)
    col6 = np.where(given[:, 6], m[:, 6], 1.0)
    rows = MotRows(
        source=source,
        frame=frame,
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


def read_mot(path: str | Path, kind: Kind) -> MotRows:
    """Read a MOTChallenge ``gt``, ``tracks`` or ``dets`` text file (see the module doc)."""
    matrix, lines = _parse_text(Path(path), kind)
    return _validate(matrix, lines, kind, str(path))


def rows_from_array(array: np.ndarray, kind: Kind, source: str = "<array>") -> MotRows:
    """Rows from an ``(N, >=6)`` float array laid out like the file; row ``i`` reads as line ``i+1``.

    Missing trailing columns may be NaN or absent, as in a short file row.
    """
    a = np.asarray(array, dtype=float)
    if a.size == 0:
        a = np.zeros((0, 9))
    if a.ndim != 2 or a.shape[1] < 6:
        raise InputError(f"{source}: {kind} rows must be an (N, >=6) array, got shape {a.shape}.")
    matrix = np.full((a.shape[0], 9), np.nan)
    matrix[:, : min(9, a.shape[1])] = a[:, :9]
    return _validate(matrix, np.arange(1, len(a) + 1), kind, source)


def read_gt(path: str | Path) -> MotRows:
    """Ground truth ``frame, id, x, y, w, h, active, class, visibility``."""
    return read_mot(path, "gt")


def read_tracks(path: str | Path) -> MotRows:
    """Tracker hypotheses ``frame, id, x, y, w, h, conf, class, ...``."""
    return read_mot(path, "tracks")


def read_dets(path: str | Path) -> MotRows:
    """Detections ``frame, -1, x, y, w, h, conf, class, ...``."""
    return read_mot(path, "dets")
