"""The settings tables: rows of a :class:`~perception.settings.core.Group`, as aligned
text, Markdown or JSON (``paddysim settings``; ``docs/settings.md`` is its Markdown)."""

from __future__ import annotations

import json
from collections.abc import Iterable

from perception.settings.core import Group, walk
from perception.tables import markdown_table

COLUMNS = ("name", "default", "allowed", "unit", "doc")


def _text(value: object) -> str:
    return json.dumps(value) if not isinstance(value, str) else value


def rows(group: Group, skip: Iterable[str] = ()) -> list[dict]:
    """One row per setting: name (dotted below the group), default, allowed, unit, doc."""
    skipped = tuple(f"{s}." for s in skip)
    out = []
    for dotted, s in walk(group):
        if dotted.startswith(skipped):
            continue
        out.append({"name": dotted, "default": s.default, "allowed": s.range_text(),
                    "unit": s.unit, "doc": s.doc})
    if group.options:
        out.append({"name": "options", "default": {}, "allowed": "a mapping",
                    "unit": "", "doc": "a plug-in's own settings (any key; checked against "
                    "the plug-in's OPTIONS when it declares them)"})
    return out


def as_json(groups: dict[str, tuple[Group, tuple[str, ...]]]) -> str:
    """``{group: {"doc", "settings": [rows], "presets"}}`` as indented JSON."""
    data = {name: {"doc": g.doc, "settings": rows(g, skip),
                   **({"presets": {k: dict(v) for k, v in g.presets.items()}}
                      if g.presets else {})}
            for name, (g, skip) in groups.items()}
    return json.dumps(data, indent=2) + "\n"


def as_text(groups: dict[str, tuple[Group, tuple[str, ...]]]) -> str:
    """One aligned table per group."""
    parts = []
    for name, (g, skip) in groups.items():
        table = [COLUMNS] + [tuple(_text(r[c]) for c in COLUMNS) for r in rows(g, skip)]
        widths = [max(len(r[i]) for r in table) for i in range(len(COLUMNS) - 1)]
        lines = [f"{name}: {g.doc}"]
        for r in table:
            lines.append("  " + "  ".join(v.ljust(w) for v, w in zip(r, widths, strict=False))
                         + "  " + r[-1])
        for preset, values in g.presets.items():
            lines.append(f"  preset {preset}: {json.dumps(dict(values)) if values else '{}'}")
        parts.append("\n".join(line.rstrip() for line in lines))
    return "\n\n".join(parts) + "\n"


def as_markdown(groups: dict[str, tuple[Group, tuple[str, ...]]], title: str = "Settings",
                intro: str = "") -> str:
    """A Markdown document: a heading and a table per group."""
    out = [f"# {title}", ""]
    if intro:
        out += [intro, ""]
    for name, (g, skip) in groups.items():
        out += [f"## {name}", "", g.doc[:1].upper() + g.doc[1:] + ".", ""]
        out.append(markdown_table(
            ["name", "default", "allowed", "unit", "doc"],
            ([f"`{r['name']}`", f"`{_text(r['default'])}`", r["allowed"], r["unit"], r["doc"]]
             for r in rows(g, skip))))
        for preset, values in g.presets.items():
            out += ["", f"Preset `{preset}`: `{json.dumps(dict(values))}`"]
        out.append("")
    return "\n".join(out)
