"""The report page of a benchmark folder (``benchmark.json``): the setup, the overall
score, the by-condition table, one row per hazard case with its episodes folded below,
each case's critical moment (the thumbnail of its worst episode: a collision first, then a
contact, then the least gap), the PNGs beside it, and links to the folder's files and
videos. A document of another shape (or another kind,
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
        _benchmark(page, doc, cases, folder)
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


def _benchmark(page: Page, doc: dict, cases: dict, folder: Path) -> None:
    setup = {k: v for k, v in doc.items() if k not in ("overall", "cases", "by_condition")}
    page.heading("Setup")
    generic.render(page, setup)
    page.heading("Overall")
    generic.render(page, doc["overall"])
    if isinstance(doc.get("by_condition"), dict) and doc["by_condition"]:
        page.heading("By scene condition")
        generic.table_of_mapping(page, doc["by_condition"], "condition")
    page.heading("Cases")
    generic.table_of_mapping(page, cases, "case", skip=("per_episode",))
    moments = [(case, path, _caption(row)) for case, summary in cases.items()
               if (row := worst_episode(summary.get("per_episode"))) is not None
               and (path := _thumbnail(folder, row)) is not None]
    if moments:
        page.heading("Critical moments")
        page.para("Per case, its worst episode: the last frame in which the actor that came "
                  "closest showed, at or before its closest approach; ground truth yellow, "
                  "the stack's tracks white with their ids.", "note")
        for _case, path, caption in moments:
            page.image(images.file_uri(path), caption, images.THUMB_WIDTH)
    for case, summary in cases.items():
        episodes = summary.get("per_episode")
        if isinstance(episodes, list) and episodes:
            folded = Page(case)
            generic.table_of_items(folded, episodes)
            page.details(f"{case}: {len(episodes)} episodes", folded)


def worst_episode(episodes) -> dict | None:
    """The episode a case's thumbnail shows: a collision first, then any contact, then
    the least gap (the lowest seed on ties); None without ``ok`` episodes."""
    ok = [e for e in episodes or [] if isinstance(e, dict) and e.get("status") == "ok"]
    if not ok:
        return None
    def gap(e):
        return (e["min_distance_m"] if isinstance(e.get("min_distance_m"), (int, float))
               else float("inf"))
    return min(ok, key=lambda e: (not e.get("collision"), not e.get("contact"), gap(e),
                                  e.get("seed", 0)))


def _thumbnail(folder: Path, row: dict) -> Path | None:
    name = row.get("thumbnail")
    if not isinstance(name, str) or "/" in name or "\\" in name:
        return None
    path = folder / "thumbnails" / name
    return path if path.is_file() else None


def _caption(row: dict) -> str:
    what = ("collision" if row.get("collision") else
            "contact with the stopped machine" if row.get("contact") else "closest approach")
    gap = row.get("min_distance_m")
    gap_text = f", least gap {gap:.2f} m" if isinstance(gap, (int, float)) else ""
    return f"{row.get('case')} seed {row.get('seed')}: {what}{gap_text}"
