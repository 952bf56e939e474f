"""The one template every model and policy card follows: fixed sections, in a fixed order."""

from __future__ import annotations

SECTIONS: tuple[str, ...] = ("What it is", "Data", "Recipe", "Figures", "Limits",
                             "How to remake")


def card_text(title: str, sections: dict[str, list[str]]) -> str:
    """The Markdown of a card: ``# title``, then one ``## `` heading per entry of
    ``SECTIONS`` with its lines. ``sections`` must name exactly those sections."""
    if set(sections) != set(SECTIONS):
        missing, extra = set(SECTIONS) - set(sections), set(sections) - set(SECTIONS)
        raise ValueError(f"card {title!r}: sections missing {sorted(missing)}, "
                         f"unknown {sorted(extra)}; a card has {list(SECTIONS)}")
    lines = [f"# {title}", ""]
    for name in SECTIONS:
        body = list(sections[name])
        while body and not body[-1].strip():
            body.pop()
        lines += [f"## {name}", "", *body, ""]
    return "\n".join(lines)


def card_sections(text: str) -> list[str]:
    """The ``## `` headings of a card's text, in order (fenced code skipped)."""
    out, fenced = [], False
    for line in text.splitlines():
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced and line.startswith("## "):
            out.append(line[3:].strip())
    return out
