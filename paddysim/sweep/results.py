"""results.csv (and results.parquet when pyarrow is importable): one row per run.

Columns: ``run_key, scenario, seed``; for a replay sweep ``replay`` (the recorded run
folder) and ``recorded.detector.weights`` (the weights that recorded it, from its
report.json); one column per ``--set`` key (its dotted name), the
key detection and tracking figures (:data:`DETECTION`, :data:`TRACKING`), the timings
(:data:`TIMING`), ``frames``, ``status`` (``ok`` / ``failed``), ``error``, ``wall_s``
(seconds the worker spent on the run) and ``warnings`` (the report's, joined by `` | ``).
A run with plug-ins (or an ONNX detector) adds the stack's identity from its report's
``perception.settings``: ``stack.GROUP`` (``name@sha256``: ``stack_label`` of
:mod:`perception.plugins`) and ``stack.GROUP.options`` (the checked options as JSON, when
any) for each such ``detector``, ``encoder`` or ``tracker``; a replay's report carries the
recorded run's detector and encoder, so rows of runs recorded with two stacks differ.

Each finished run is appended as one line with a single ``write`` on a file opened for
appending, then flushed to disk, so a killed sweep leaves whole lines only; when a row
brings a new column, or when the sweep ends, the file is rewritten through a temporary
file and a rename, keeping the latest row of each run key. Reading takes the latest row
of each key, which is what resuming uses.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterable
from pathlib import Path

from paddysim.util.fileio import atomic_path, write_text_atomic
from perception.plugins import stack_label

HEAD = ("run_key", "scenario", "seed")
DETECTION = ("mIoU", "mIoU_matched", "precision", "recall", "AP50")
TRACKING = ("MOTA", "MOTP", "IDF1", "HOTA", "DetA", "AssA", "IDSW", "Frag", "FP", "FN",
            "MT", "ML")
TIMING = ("render_fps", "e2e_fps", "render_ms", "detect_ms", "encode_ms", "track_ms")
TAIL = ("frames", "status", "error", "wall_s", "warnings")
STACK_PREFIX = "stack."  # the plug-in identity columns: stack.detector, stack.tracker …
STACK_GROUPS = ("detector", "encoder", "tracker")
FIGURES = DETECTION + TRACKING + TIMING
_STANDARD = frozenset(HEAD + FIGURES + TAIL)
_TEXT = frozenset({"run_key", "scenario", "status", "error", "warnings"})


def figures_from_report(report: dict) -> dict:
    """The report's key figures as flat columns (missing sections: no columns)."""
    row: dict = {}
    for section, names in (("detection", DETECTION), ("tracking", TRACKING),
                           ("timing", TIMING)):
        values = report.get(section) or {}
        for name in names:
            if name in values:
                row[name] = _round(values[name])
    row["frames"] = report.get("frames")
    row.update(stack_from_report(report))
    if isinstance(report.get("warnings"), list):
        row["warnings"] = " | ".join(str(w) for w in report["warnings"])
    return row


def stack_from_report(report: dict) -> dict:
    """``stack.GROUP`` (and ``stack.GROUP.options``) for each plug-in the report's
    ``perception.settings`` records (``{}`` for a stack of built-ins)."""
    perception = report.get("perception")
    settings = perception.get("settings") if isinstance(perception, dict) else None
    row: dict = {}
    for group in STACK_GROUPS:
        record = (settings or {}).get(group) if isinstance(settings, dict) else None
        record = record.get("plugin") if isinstance(record, dict) else None
        if not isinstance(record, dict):
            continue
        row[f"{STACK_PREFIX}{group}"] = stack_label(record)
        if record.get("options"):
            row[f"{STACK_PREFIX}{group}.options"] = json.dumps(
                record["options"], sort_keys=True, separators=(",", ":"))
    return row


def is_stack_column(column: str) -> bool:
    """Whether ``column`` is a plug-in identity column (``stack.…``)."""
    return column.startswith(STACK_PREFIX)


def _round(value):
    if isinstance(value, float):
        return round(value, 6) if math.isfinite(value) else value
    return value


def column_order(setting_keys: Iterable[str]) -> list[str]:
    """HEAD, the settings in order, the figures, then TAIL."""
    settings = list(dict.fromkeys(k for k in setting_keys if k not in _STANDARD))
    return list(HEAD) + settings + list(FIGURES + TAIL)


def setting_columns(columns: Iterable[str]) -> list[str]:
    """The columns that are settings (all but the standard ones)."""
    return [c for c in columns if c not in _STANDARD]


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def _line(columns: list[str], row: dict) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([_cell(row.get(c)) for c in columns])
    return buf.getvalue()


def read_rows(path: str | os.PathLike) -> tuple[list[str], dict[str, dict]]:
    """The header and the latest row of each run key (values as strings); a line cut
    short by a crash (no status) is ignored."""
    path = Path(path)
    if not path.is_file():
        return [], {}
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        header = list(reader.fieldnames or [])
        rows: dict[str, dict] = {}
        for row in reader:
            if row.get("run_key") and row.get("status") in ("ok", "failed"):
                rows.pop(row["run_key"], None)  # keep file order of the latest rows
                rows[row["run_key"]] = {k: (v if v is not None else "") for k, v in row.items()
                                        if k is not None}
    return header, rows


class ResultsTable:
    """results.csv of one sweep folder: :meth:`add` per finished run, :meth:`close` at the
    end (compacts the file and writes Parquet)."""

    def __init__(self, out_dir: str | os.PathLike, setting_keys: Iterable[str]) -> None:
        self.out_dir = Path(out_dir)
        self.csv_path = self.out_dir / "results.csv"
        self.parquet_path = self.out_dir / "results.parquet"
        header, self.rows = read_rows(self.csv_path)
        self.columns = column_order(setting_columns(header) + list(setting_keys))
        self._header_written = header == self.columns
        self.out_dir.mkdir(parents=True, exist_ok=True)

    def finished_ok(self) -> set[str]:
        """Run keys whose latest row has status ok (a resumed sweep skips them)."""
        return {k for k, r in self.rows.items() if r.get("status") == "ok"}

    def add(self, row: dict) -> None:
        """Record one finished run (appended at once, or the file rewritten when the row
        brings a new column)."""
        row = {k: _cell(v) for k, v in row.items()}
        new = [c for c in row if c not in self.columns]
        self.rows.pop(row["run_key"], None)
        self.rows[row["run_key"]] = row
        if new or not self._header_written:
            self.columns = column_order(setting_columns(self.columns) + new)
            self.rewrite()
            return
        fd = os.open(self.csv_path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, _line(self.columns, row).encode("utf-8"))
            os.fsync(fd)
        finally:
            os.close(fd)

    def reorder(self, keys: Iterable[str]) -> None:
        """Rows of ``keys`` first, in that order (e.g. the grid's), then the others."""
        first = {k: self.rows[k] for k in keys if k in self.rows}
        self.rows = {**first, **{k: r for k, r in self.rows.items() if k not in first}}

    def rewrite(self) -> None:
        """results.csv anew (one row per run key) via a temporary file and a rename."""
        text = _line(self.columns, {c: c for c in self.columns})
        text += "".join(_line(self.columns, r) for r in self.rows.values())
        write_text_atomic(self.csv_path, text)
        self._header_written = True

    def close(self) -> Path | None:
        """Compact results.csv; write results.parquet when pyarrow is importable (its
        path, else None)."""
        self.rewrite()
        return write_parquet(self.parquet_path, self.columns, list(self.rows.values()))


def typed_columns(columns: list[str], rows: list[dict]) -> dict[str, list]:
    """Each column as a list of int, float, bool or str (empty cells: None)."""
    out: dict[str, list] = {}
    for col in columns:
        cells = [r.get(col, "") for r in rows]
        out[col] = list(cells) if col in _TEXT else _typed(cells)
    return out


def _typed(cells: list[str]) -> list:
    present = [c for c in cells if c != ""]
    for kind in (int, float):
        try:
            [kind(c) for c in present]
        except ValueError:
            continue
        return [kind(c) if c != "" else None for c in cells]
    if present and all(c in ("true", "false") for c in present):
        return [c == "true" if c != "" else None for c in cells]
    return [c if c != "" else None for c in cells]


def write_parquet(path: Path, columns: list[str], rows: list[dict]) -> Path | None:
    """The table as Parquet (atomically); None when pyarrow is not installed."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    table = pa.table(typed_columns(columns, rows))
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)
    return path
