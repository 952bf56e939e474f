"""The report page of a suite folder (``summary.json`` and one run folder per scenario):
the scenario × expectation table, the key figures with the combined and mean lines, and
links to each scenario's own page."""

from __future__ import annotations

from pathlib import Path

from paddysim.report.html import Page, fmt
from paddysim.report.reading import read_json

MARK = {True: "✓", False: "✗"}


def build(folder: Path, name: str) -> Page:
    """The page of the suite folder ``folder``, titled ``name``."""
    summary = read_json(folder / "summary.json", "suite summary")
    scenarios = [s for s in summary.get("scenarios") or [] if isinstance(s, dict)]
    passed = summary.get("passed")
    page = Page(f"Suite: {name}")
    page.para(f"{len(scenarios)} scenarios; "
              + ("all expectations met" if passed else "an expectation failed or a "
                 "scenario crashed"), "pass" if passed else "fail")
    _expectations(page, scenarios)
    _figures(page, summary, scenarios)
    errors = [(s.get("name"), str(s.get("error")).splitlines()[0]) for s in scenarios
              if s.get("error")]
    if errors:
        page.heading("Errors")
        page.table(["scenario", "error"], errors, ["fail"] * len(errors))
    page.heading("Scenario pages")
    page.link_list((f"{s['name']}/report.html", str(s["name"])) for s in scenarios
                   if isinstance(s.get("name"), str)
                   and (folder / s["name"] / "report.html").is_file())
    files = sorted(p.name for p in folder.iterdir() if p.is_file()
                   and not p.name.startswith(".") and p.name != "report.html")
    page.heading("Files")
    page.link_list((n, n) for n in files)
    return page


def _bounds(bounds: dict) -> str:
    parts = []
    if isinstance(bounds, dict):
        if bounds.get("min") is not None:
            parts.append(f">= {fmt(bounds['min'])}")
        if bounds.get("max") is not None:
            parts.append(f"<= {fmt(bounds['max'])}")
    return " and ".join(parts)


def _expectations(page: Page, scenarios: list[dict]) -> None:
    keys = sorted({c.get("key") for s in scenarios for c in s.get("checks") or []
                   if isinstance(c, dict) and isinstance(c.get("key"), str)})
    page.heading("Scenario × expectation")
    if not keys:
        page.para("no scenario declares expectations", "note")
        return
    rows, classes = [], []
    for s in scenarios:
        checks = {c.get("key"): c for c in s.get("checks") or [] if isinstance(c, dict)}
        row = [s.get("name")]
        for k in keys:
            c = checks.get(k)
            row.append("" if c is None else
                       f"{fmt(c.get('value'))} {MARK[bool(c.get('passed'))]} "
                       f"({_bounds(c.get('bounds'))})")
        row.append("ERROR" if s.get("error") else ("pass" if s.get("passed") else "FAIL"))
        rows.append(row)
        classes.append("pass" if s.get("passed") else "fail")
    page.table(["scenario", *keys, "result"], rows, classes)


def _figures(page: Page, summary: dict, scenarios: list[dict]) -> None:
    cols: list[str] = []
    for s in scenarios:
        for k in s.get("figures") or {}:
            if k not in cols:
                cols.append(k)  # the suite's own column order (mIoU … FPS)
    if not cols:
        return
    rows = [[s.get("name"), *[(s.get("figures") or {}).get(k) for k in cols],
             s.get("seconds")] for s in scenarios]
    for label in ("combined", "mean of scenarios"):
        figures = summary.get(label)
        if isinstance(figures, dict):
            rows.append([label, *[figures.get(k) for k in cols], None])
    page.heading("Figures")
    page.table(["scenario", *cols, "seconds"], rows)
