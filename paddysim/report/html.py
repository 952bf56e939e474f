"""A tiny HTML builder for self-contained report pages: every text escaped, every link
relative, images as ``data:`` URIs, one inline style sheet, no script.

A page is a list of HTML fragments (strings already escaped); the helpers below make them.
The output depends only on what is added, in the order it is added: no clock, no random
ids, so the same folder gives the same bytes.
"""

from __future__ import annotations

import base64
import html
import math
import re
from collections.abc import Iterable, Sequence
from urllib.parse import quote

_STYLE = """
body{font:14px/1.4 system-ui,sans-serif;margin:1.5em auto;max-width:72em;color:#222;padding:0 1em}
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:1.6em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:.5em 0;display:block;overflow-x:auto;max-width:100%}
th,td{border:1px solid #ccc;padding:.2em .6em;text-align:right;vertical-align:top}
th{background:#f0f0f0}td:first-child,th:first-child{text-align:left}
.pass{background:#e3f6e3}.fail{background:#fbe0e0}
figure{display:inline-block;margin:.4em;vertical-align:top}
figcaption{font-size:.85em;max-width:24em}img{max-width:100%;border:1px solid #ccc}
.note{color:#666}
""".strip()

# a scheme before the first "/" ("http:", "javascript:", "file:") makes a link non-relative
_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")


def esc(value: object) -> str:
    """``value`` as text safe inside an element or a quoted attribute."""
    return html.escape(str(value), quote=True)


def fmt(value: object) -> str:
    """A table cell's text: ``-`` for None, integers and strings as they are, other numbers
    with 4 significant digits, booleans as yes/no, lists joined by commas."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.4g}"
    if isinstance(value, list | tuple):
        return ", ".join(fmt(v) for v in value)
    return str(value)


def relative_href(href: str) -> str:
    """``href`` checked to name a file beside the page (no scheme, no absolute path)."""
    if _SCHEME.match(href) or href.startswith(("/", "\\")):
        raise ValueError(f"report links must be relative paths, got {href!r}")
    return href


def file_href(path: str) -> str:
    """The URL of a file beside the page, ``path`` relative with ``/`` separators:
    percent-encoded, so that no file name (``a:b``, ``#x``, ``?y``) reads as a scheme,
    fragment or query."""
    return relative_href(quote(path))


def data_uri(data: bytes, mime: str) -> str:
    """``data:MIME;base64,…`` of ``data``."""
    return f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"


class Page:
    """One report page: add fragments in order, then :meth:`render`."""

    def __init__(self, title: str) -> None:
        self.title = title
        self.parts: list[str] = [f"<h1>{esc(title)}</h1>"]

    def heading(self, text: str) -> None:
        self.parts.append(f"<h2>{esc(text)}</h2>")

    def para(self, text: str, cls: str | None = None) -> None:
        attr = f' class="{esc(cls)}"' if cls else ""
        self.parts.append(f"<p{attr}>{esc(text)}</p>")

    def link_list(self, links: Iterable[tuple[str, str]]) -> None:
        """``(path, text)`` pairs as a bulleted list of links to files beside the page."""
        items = "".join(f'<li><a href="{esc(file_href(h))}">{esc(t)}</a></li>'
                        for h, t in links)
        if items:
            self.parts.append(f"<ul>{items}</ul>")

    def table(self, head: Sequence[object], rows: Iterable[Sequence[object]],
              classes: Sequence[str | None] | None = None, caption: str | None = None) -> None:
        """A table; cells through :func:`fmt`. ``classes``: an optional CSS class a row."""
        rows = list(rows)
        classes = list(classes) if classes is not None else [None] * len(rows)
        out = ["<table>"]
        if caption:
            out.append(f"<caption>{esc(caption)}</caption>")
        out.append("<tr>" + "".join(f"<th>{esc(fmt(h))}</th>" for h in head) + "</tr>")
        for row, cls in zip(rows, classes, strict=True):
            attr = f' class="{esc(cls)}"' if cls else ""
            out.append(f"<tr{attr}>" + "".join(f"<td>{esc(fmt(c))}</td>" for c in row)
                       + "</tr>")
        out.append("</table>")
        self.parts.append("".join(out))

    def image(self, uri: str, caption: str, width: int | None = None) -> None:
        """A figure of an embedded image (``uri`` a ``data:image/…`` URI)."""
        if not uri.startswith("data:image/"):
            raise ValueError("report images are embedded data: URIs")
        w = f' width="{int(width)}"' if width else ""
        self.parts.append(f'<figure><img src="{uri}" alt="{esc(caption)}"{w}>'
                          f"<figcaption>{esc(caption)}</figcaption></figure>")

    def video(self, href: str, text: str) -> None:
        """A player and a link for a video file beside the page."""
        h = esc(file_href(href))
        self.parts.append(f'<p><video controls preload="none" width="480" src="{h}"></video>'
                          f'<br><a href="{h}">{esc(text)}</a></p>')

    def details(self, summary: str, build: Page) -> None:
        """``build``'s fragments (its title dropped) folded under ``summary``."""
        self.parts.append(f"<details><summary>{esc(summary)}</summary>"
                          + "".join(build.parts[1:]) + "</details>")

    def render(self) -> str:
        """The whole document."""
        return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
                f"<title>{esc(self.title)}</title><style>{_STYLE}</style></head>\n<body>\n"
                + "\n".join(self.parts) + "\n</body></html>\n")
