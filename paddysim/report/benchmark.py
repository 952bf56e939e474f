"""The report page of a benchmark folder (``benchmark.json``): the setup, the overall
score, one row per hazard case with its episodes folded below, the PNGs beside it, and
links to the folder's files and videos. A document of another shape (or another kind,
e.g. a suite comparison's ``compare.json``) shows as tables through
:mod:`paddysim.report.generic`."""

from __future__ import annotations

from pathlib import Path

from paddysim.report import generic, images
from paddysim.report.html import Page
from paddysim.report.reading import read_json


def build(folder: Path, name: str, main: str = "benchmark.json",
          title: str = "Benchmark") -> Page:
    """The page of ``folder`` (titled ``name``) whose main file is ``main``."""
    doc = read_json(folder / main, title.lower())
    page = Page(f"{title}: {name}")
    cases = doc.get("cases")
    if isinstance(doc.get("overall"), dict) and isinstance(cases, dict) and \
            all(isinstance(c, dict) for c in cases.values()):
        _benchmark(page, doc, cases)
    else:
        generic.render(page, doc)
    pngs = sorted(folder.glob("*.png"))
    if pngs:
        page.heading("Plots")
        for path in pngs:
            page.image(images.file_uri(path), path.name)
    videos = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*.mp4")
                    if not any(part.startswith(".") for part in p.relative_to(folder).parts))
    if videos:
        page.heading("Videos")
        page.link_list((v, v) for v in videos)
    page.heading("Files")
    page.link_list((p.name, p.name) for p in sorted(folder.iterdir())
                   if p.is_file() and not p.name.startswith(".") and p.name != "report.html")
    return page


def _benchmark(page: Page, doc: dict, cases: dict) -> None:
    setup = {k: v for k, v in doc.items() if k not in ("overall", "cases")}
    page.heading("Setup")
    generic.render(page, setup)
    page.heading("Overall")
    generic.render(page, doc["overall"])
    page.heading("Cases")
    generic.table_of_mapping(page, cases, "case", skip=("per_episode",))
    for case, summary in cases.items():
        episodes = summary.get("per_episode")
        if isinstance(episodes, list) and episodes:
            folded = Page(case)
            generic.table_of_items(folded, episodes)
            page.details(f"{case}: {len(episodes)} episodes", folded)
