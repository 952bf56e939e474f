"""The report page of a detection-area folder (``detection_area.json`` and its
``heatmap_TARGET.png`` maps): the zone scores per target, the heat maps, the settings and
counts, and every cell's record folded away."""

from __future__ import annotations

from pathlib import Path

from paddysim.report import generic, images
from paddysim.report.html import Page
from paddysim.report.reading import read_json


def build(folder: Path, name: str) -> Page:
    """The page of the detection-area folder ``folder``, titled ``name``."""
    doc = read_json(folder / "detection_area.json", "detection-area map")
    page = Page(f"Detection area: {name}")
    zones = doc.get("zones") if isinstance(doc.get("zones"), dict) else {}
    targets = zones.get("targets")
    if isinstance(targets, list) and targets:
        page.heading("Zone scores by target")
        generic.table_of_items(page, targets)
    if isinstance(zones.get("note"), str):
        page.para(zones["note"], "note")
    maps = sorted(folder.glob("heatmap_*.png"))
    if maps:
        page.heading("Heat maps")
        for path in maps:
            page.image(images.file_uri(path), path.name)
    for key in ("counts", "grid", "settings"):
        if key in doc:
            generic.render(page, doc[key], key)
    cells = doc.get("cells")
    if isinstance(cells, list) and cells:
        folded = Page("cells")
        generic.table_of_items(folded, cells)
        page.details(f"every cell ({len(cells)} records)", folded)
    rest = {k: v for k, v in doc.items()
            if k not in ("zones", "counts", "grid", "settings", "cells")}
    if rest:
        generic.render(page, rest, "other fields")
    page.heading("Files")  # timing.json among them: the one file two equal maps differ in
    page.link_list((p.name, p.name) for p in sorted(folder.iterdir())
                   if p.is_file() and not p.name.startswith(".") and p.name != "report.html")
    return page
