"""One Markdown table writer for every report, card and results page."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from perception.errors import InputError


def _cell(value: object) -> str:
    """A cell's text: ``|`` escaped, line breaks as spaces, ``None`` as an en dash."""
    text = "–" if value is None else str(value)
    return text.replace("|", "\\|").replace("\r\n", " ").replace("\n", " ")


_RULES = {None: "---", "l": ":---", "c": ":---:", "r": "---:"}


def markdown_table(headers: Sequence[object], rows: Iterable[Sequence[object]],
                   align: Sequence[str | None] | None = None) -> str:
    """A GitHub-flavoured Markdown table: a header row, the ``|---|`` rule, one line per
    row, no trailing newline. Each row must have as many cells as ``headers``.

    ``align``: per column ``"l"``, ``"c"``, ``"r"`` or ``None`` (the renderer's default;
    the rule cell ``---``), giving ``:---``, ``:---:``, ``---:``; ``None`` for the whole
    table leaves every column at the default."""
    head = [_cell(h) for h in headers]
    rules = ["---"] * len(head) if align is None else [_RULES.get(a, "") for a in align]
    if len(rules) != len(head) or "" in rules:
        raise InputError(f"markdown table align = {align!r}: give one of l, c, r or None "
                         f"for each of the {len(head)} columns.")
    lines = ["| " + " | ".join(head) + " |", "|" + "".join(r + "|" for r in rules)]
    for i, row in enumerate(rows):
        cells = [_cell(c) for c in row]
        if len(cells) != len(head):
            raise ValueError(f"table row {i}: {len(cells)} cells for {len(head)} columns")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
