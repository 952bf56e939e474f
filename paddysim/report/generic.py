"""Any JSON document as tables: the renderer for report files this package has no page of
its own for (and for the parts of known ones that have no fixed layout).

Objects become a ``key | value`` table of their scalar fields followed by a section for
each nested field; lists of objects, and objects whose values are all objects, become one
table (a row an item, a column for each key any item has); lists of scalars one cell.
Deeper nesting shows as compact JSON in the cell. Keys keep the file's order (the same
file, the same page).
"""

from __future__ import annotations

import json
from typing import Any

from paddysim.report.html import Page

MAX_ROWS = 5000  # a longer list is cut (the page says so)
MAX_DEPTH = 4


def _scalar(v: Any) -> bool:
    return v is None or isinstance(v, bool | int | float | str)


def _cell(v: Any) -> Any:
    if _scalar(v):
        return v
    if isinstance(v, list) and all(_scalar(x) for x in v) and len(v) <= 16:
        return list(v)
    text = json.dumps(v, sort_keys=True, separators=(",", ":"))
    return text if len(text) <= 200 else text[:197] + "..."


def render(page: Page, data: Any, path: str = "", depth: int = 0) -> None:
    """``data`` appended to ``page`` under the heading ``path`` (dotted keys)."""
    if path:
        page.heading(path)
    if isinstance(data, dict | list) and not data:
        page.para("none", "note")
    elif isinstance(data, dict) and all(isinstance(v, dict) for v in data.values()):
        table_of_mapping(page, data)
    elif isinstance(data, dict):
        keys = list(data)
        flat = [(k, _cell(data[k])) for k in keys if _scalar(data[k]) or depth >= MAX_DEPTH
                or (isinstance(data[k], list) and all(_scalar(x) for x in data[k]))]
        if flat:
            page.table(["field", "value"], flat)
        for k in keys:
            v = data[k]
            if depth < MAX_DEPTH and (isinstance(v, dict) or (
                    isinstance(v, list) and not all(_scalar(x) for x in v))):
                render(page, v, f"{path}.{k}" if path else str(k), depth + 1)
    elif isinstance(data, list):
        table_of_items(page, data)
    else:
        page.table(["value"], [[_cell(data)]])


def table_of_items(page: Page, items: list) -> None:
    """A list as one table: objects a row each (their scalar keys the columns)."""
    dicts = [x for x in items if isinstance(x, dict)]
    if len(dicts) != len(items):
        page.table(["#", "value"], [[i, _cell(x)] for i, x in enumerate(items[:MAX_ROWS])])
    else:
        cols = _columns(dicts)
        page.table(cols, [[_cell(d.get(c)) for c in cols] for d in dicts[:MAX_ROWS]])
    if len(items) > MAX_ROWS:
        page.para(f"first {MAX_ROWS} of {len(items)} rows shown", "note")


def table_of_mapping(page: Page, mapping: dict, key_label: str = "name",
                     skip: tuple[str, ...] = ()) -> None:
    """An object of objects as one table: a row each (its key first), a column for each
    field any of them has but those in ``skip``."""
    rows = list(mapping.items())[:MAX_ROWS]
    cols = [c for c in _columns([v for _, v in rows]) if c not in skip]
    page.table([key_label, *cols], [[k, *[_cell(v.get(c)) for c in cols]] for k, v in rows])
    if len(mapping) > MAX_ROWS:
        page.para(f"first {MAX_ROWS} of {len(mapping)} rows shown", "note")


def _columns(dicts: list[dict]) -> list[str]:
    """Every key of ``dicts``, in the order first seen."""
    return list(dict.fromkeys(str(k) for d in dicts for k in d))
