"""A suite of scenarios with expectations: the CI gate for perception changes.

Scenario files may carry ``expect:``, a mapping from a dotted report key to bounds, e.g.
``{tracking.IDSW: {max: 0}, detection.mIoU: {min: 0.75}}``. A suite runs each selected
scenario through the closed loop, checks its expectations, and writes ``summary.json``,
``summary.md`` and (optionally) JUnit XML. Beside the per-scenario figures, both give the
figures over all scenarios that ran, ``combined`` (TrackEval's way: counts summed, then
the metric) and ``mean of scenarios`` (unweighted); see :func:`summary_figures`.
"""

from __future__ import annotations

import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

from paddysim.loop import pipeline, runner
from paddysim.scenario import Scenario
from paddysim.util.fileio import write_json_atomic, write_text_atomic
from perception.metrics.combine import combine_counts, mean_of
from perception.tables import markdown_table

TABLE_KEYS = [("mIoU", "detection.mIoU"), ("AP50", "detection.AP50"),
              ("MOTA", "tracking.MOTA"), ("IDF1", "tracking.IDF1"), ("HOTA", "tracking.HOTA"),
              ("IDSW", "tracking.IDSW"), ("FPS", "timing.e2e_fps")]
COMBINED = "combined"
MEAN = "mean of scenarios"


def lookup(report: dict, dotted: str):
    """``report['a']['b']`` for 'a.b'; None when absent."""
    node = report
    for key in dotted.split("."):
        if not isinstance(node, dict) or key not in node:
            return None
        node = node[key]
    return node


@dataclass
class Check:
    key: str
    bounds: dict
    value: float | None

    @property
    def passed(self) -> bool:
        if self.value is None:
            return False
        lo, hi = self.bounds.get("min"), self.bounds.get("max")
        return (lo is None or self.value >= lo) and (hi is None or self.value <= hi)

    def describe(self) -> str:
        want = " and ".join(f"{'>=' if k == 'min' else '<='} {v}" for k, v in self.bounds.items())
        got = "missing" if self.value is None else f"{self.value:.4g}"
        return f"{self.key} = {got}, expected {want}"


@dataclass
class ScenarioResult:
    name: str
    report: dict = field(default_factory=dict)
    checks: list[Check] = field(default_factory=list)
    error: str | None = None
    seconds: float = 0.0

    @property
    def passed(self) -> bool:
        return self.error is None and all(c.passed for c in self.checks)


def check_expectations(scenario: Scenario, report: dict) -> list[Check]:
    return [Check(key, bounds, lookup(report, key))
            for key, bounds in scenario.data["expect"].items()]


def run_suite(scenarios: list[Scenario], out_dir: Path, perception_config: dict,
              options: runner.RunOptions) -> list[ScenarioResult]:
    results = []
    for scenario in scenarios:
        res = ScenarioResult(scenario.name)
        t0 = time.perf_counter()
        try:
            perception = pipeline.build(perception_config, scenario.seed)
            res.report = runner.run(scenario, out_dir / scenario.name, options, perception)
            res.checks = check_expectations(scenario, res.report)
        except Exception as err:  # noqa: BLE001 - a crash is a failed scenario, not the suite
            res.error = f"{type(err).__name__}: {err}\n{traceback.format_exc(limit=6)}"
        res.seconds = round(time.perf_counter() - t0, 2)
        results.append(res)
    return results


def format_cell(v: object) -> str:
    """A figure as a table cell: ``-`` when absent, integers as they are, else 3 decimals."""
    if v is None:
        return "-"
    return str(v) if isinstance(v, int) else f"{v:.3f}"


def summary_figures(reports: list[dict], keys: list[tuple[str, str]]) -> dict[str, dict]:
    """Figures over several scenarios' reports, two ways, each column of ``keys``
    (``(column, dotted report key)``) in both:

    - ``combined``: TrackEval's combination, counts summed over the scenarios first
      (:func:`perception.metrics.combine.combine_counts` on each report's
      ``tracking.counts``); ``None`` for a column that is not a combinable tracking
      figure, or when a report carries no counts;
    - ``mean of scenarios``: the unweighted mean of the per-scenario values (every
      scenario counts once, however long), ``None`` where no scenario has the value.
    """
    counts = [lookup(r, "tracking.counts") for r in reports]
    combined = combine_counts(counts) if counts and all(c is not None for c in counts) else {}
    out: dict[str, dict] = {COMBINED: {}, MEAN: {}}
    for column, dotted in keys:
        group, _, name = dotted.partition(".")
        out[COMBINED][column] = combined.get(name) if group == "tracking" else None
        out[MEAN][column] = mean_of(lookup(r, dotted) for r in reports)
    return out


def table(results: list[ScenarioResult], markdown: bool = False) -> str:
    """One line per scenario with the key figures; failed expectations marked with ✗.

    Below them, over the scenarios that ran, a ``combined`` line (TrackEval's counts-first
    combination; ``-`` for the figures it does not cover) and a ``mean of scenarios``
    line (:func:`summary_figures`)."""
    head = ["scenario", *[k for k, _ in TABLE_KEYS], "result"]
    rows = []
    for r in results:
        failed = {c.key for c in r.checks if not c.passed}
        cells = [r.name]
        for _, key in TABLE_KEYS:
            cells.append(format_cell(lookup(r.report, key)) + (" ✗" if key in failed else ""))
        cells.append("ERROR" if r.error else ("pass" if r.passed else "FAIL"))
        rows.append(cells)
    ran = [r.report for r in results if r.error is None]
    if ran:
        for label, figures in summary_figures(ran, TABLE_KEYS).items():
            rows.append([label, *[format_cell(figures[k]) for k, _ in TABLE_KEYS], ""])
    if markdown:
        return markdown_table(head, rows)
    widths = [max(len(str(x)) for x in col) for col in zip(head, *rows, strict=True)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    return "\n".join([fmt.format(*head)] + [fmt.format(*c) for c in rows])


def failures(results: list[ScenarioResult]) -> list[str]:
    out = []
    for r in results:
        if r.error:
            out.append(f"{r.name}: {r.error.splitlines()[0]}")
        out += [f"{r.name}: {c.describe()}" for c in r.checks if not c.passed]
    return out


def write_outputs(results: list[ScenarioResult], out_dir: Path, junit: Path | None) -> None:
    summary = {
        "passed": all(r.passed for r in results),
        "scenarios": [{"name": r.name, "passed": r.passed, "seconds": r.seconds,
                       "error": r.error,
                       "checks": [{"key": c.key, "bounds": c.bounds, "value": c.value,
                                   "passed": c.passed} for c in r.checks],
                       "figures": {k: lookup(r.report, key) for k, key in TABLE_KEYS}}
                      for r in results],
    }
    ran = [r.report for r in results if r.error is None]
    if ran:
        summary.update(summary_figures(ran, TABLE_KEYS))
    write_json_atomic(out_dir / "summary.json", summary)
    md = ["# paddysim suite", "", table(results, markdown=True), ""]
    fails = failures(results)
    md += (["## Failed expectations", ""] + [f"- {f}" for f in fails]) if fails else \
        ["All expectations met."]
    write_text_atomic(out_dir / "summary.md", "\n".join(md) + "\n")
    if junit is not None:
        write_text_atomic(junit, junit_xml(results))


def junit_xml(results: list[ScenarioResult]) -> str:
    n_fail = sum(1 for r in results if r.error is None and not r.passed)
    n_err = sum(1 for r in results if r.error is not None)
    total = sum(r.seconds for r in results)
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<testsuite name="paddysim" tests="{len(results)}" failures="{n_fail}" '
             f'errors="{n_err}" time="{total:.2f}">']
    for r in results:
        lines.append(f'  <testcase classname="paddysim.evaluation.suite" name={quoteattr(r.name)} '
                     f'time="{r.seconds:.2f}">')
        if r.error:
            lines.append(f"    <error message={quoteattr(r.error.splitlines()[0])}>"
                         f"{_escape(r.error)}</error>")
        for c in r.checks:
            if not c.passed:
                lines.append(f"    <failure message={quoteattr(c.describe())}/>")
        lines.append("  </testcase>")
    lines.append("</testsuite>")
    return "\n".join(lines) + "\n"


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
