"""Self-contained HTML reports (``report.html``) of output folders: no network, no script,
inline CSS, images embedded as ``data:`` URIs, links only to files in the folder. The same
folder gives the same bytes (nothing from the clock; everything sorted).

Kinds, told apart by their main file: a suite (``summary.json``; its scenarios' run
folders get pages too), a run (``report.json``), a detection-area map
(``detection_area.json``), a benchmark (``benchmark.json``) and a suite comparison
(``compare.json``). :func:`write_report` writes the page; ``paddysim report DIR`` calls it.
"""

from __future__ import annotations

from pathlib import Path

from perception.errors import InputError

NAME = "report.html"
KINDS = {"summary.json": "suite", "report.json": "run",
         "detection_area.json": "detection area", "benchmark.json": "benchmark",
         "compare.json": "suite comparison"}


def kind_of(folder: Path) -> str:
    """The folder's kind (see the module doc); InputError when it is none of them."""
    if not folder.is_dir():
        raise InputError(f"{folder}: no such folder; paddysim report takes a run, suite, "
                         "benchmark or detection-area folder.")
    for name, kind in KINDS.items():
        if (folder / name).is_file():
            return kind
    raise InputError(f"{folder}: not a report folder; it holds none of "
                     f"{', '.join(KINDS)} (a run, suite, detection-area, benchmark or "
                     "suite-comparison folder).")


def render(folder: str | Path, name: str | None = None) -> str:
    """The HTML text of ``folder``'s page; ``name`` titles it (default the folder's name:
    a staging folder passes the name it will have)."""
    folder = Path(folder)
    name = name or folder.name
    kind = kind_of(folder)
    if kind == "suite":
        from paddysim.report.suite import build
        page = build(folder, name)
    elif kind == "run":
        from paddysim.report.run import build
        page = build(folder)
    elif kind == "detection area":
        from paddysim.report.detection_area import build
        page = build(folder, name)
    elif kind == "benchmark":
        from paddysim.report.benchmark import build
        page = build(folder, name)
    else:
        from paddysim.report.benchmark import build
        page = build(folder, name, "compare.json", "Suite comparison")
    return page.render()


def write_report(folder: str | Path, name: str | None = None) -> Path:
    """Write ``folder/report.html`` atomically (for a suite, each scenario's run folder's
    page first, so that the suite's links work); returns its path. ``name``: as in
    :func:`render`."""
    from perception.fileio import write_text_atomic

    folder = Path(folder)
    if kind_of(folder) == "suite":
        for sub in sorted(p for p in folder.iterdir() if p.is_dir()
                          and not p.name.startswith(".") and (p / "report.json").is_file()):
            write_text_atomic(sub / NAME, render(sub))
    return write_text_atomic(folder / NAME, render(folder, name))


def write_report_after(folder: str | Path, name: str | None = None) -> Path | None:
    """:func:`write_report` at the end of a command whose own outputs are complete: a
    failure is a warning on stderr (``paddysim report DIR`` remakes the page), never a
    reason to lose those outputs."""
    import sys

    try:
        return write_report(folder, name)
    except Exception as err:  # noqa: BLE001 - the report is a view; the results matter
        print(f"paddysim: warning: report.html not written ({type(err).__name__}: {err}); "
              f"'paddysim report DIR' makes it", file=sys.stderr)
        return None
