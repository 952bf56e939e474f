"""``paddysim suite --compare KEY=v1,v2,…``: the same scenarios under several settings of
one perception key, in one table (scenario × setting) of identity figures.

Each setting is a full suite run into ``OUT/KEY=VALUE/`` (closed loop, the same seeds:
the world does not depend on perception, so every setting sees the same frames). The
table (``compare.md``, ``compare.json`` in ``OUT``) holds per scenario and setting IDSW,
IDF1, HOTA, AssA and the tracker's median ms per frame; a last block gives, per setting,
the figures over its scenarios two ways: ``combined`` (TrackEval's: counts summed over the
scenarios, then the metric; so IDSW is the sum) and ``mean of scenarios`` (unweighted).
"""

from __future__ import annotations

import copy
from pathlib import Path

from paddysim.evaluation import suite
from paddysim.loop import pipeline, runner
from paddysim.util.fileio import write_json_atomic, write_text_atomic
from perception.errors import InputError
from perception.tables import markdown_table

COLUMNS = [("IDSW", "tracking.IDSW"), ("IDF1", "tracking.IDF1"), ("HOTA", "tracking.HOTA"),
           ("AssA", "tracking.AssA"), ("track ms", "timing.track_ms")]


def parse_compare(text: str, base: dict) -> tuple[str, list]:
    """``KEY=v1,v2,…`` → (key, parsed values); each value is checked on a copy of ``base``
    (an unknown key is an InputError naming it)."""
    from paddysim.util.settings import parse_value

    key, sep, values = text.partition("=")
    key = key.strip()
    items = [v.strip() for v in values.split(",") if v.strip()]
    if not sep or not key or not items:
        raise InputError(f"--compare {text!r}: expected KEY=v1,v2,... such as "
                         "tracker.kind=deepsort,sort,bytetrack,strongsort")
    parsed = [parse_value(v) for v in items]
    for v in parsed:
        pipeline.set_dotted(copy.deepcopy(base), key, v)
    return key, parsed


def run_compare(scenarios: list, out_dir: Path, base: dict, options: runner.RunOptions,
                key: str, values: list) -> dict:
    """Run every setting; returns the JSON-ready comparison (also written to ``out_dir``)."""
    settings = []
    for value in values:
        config = copy.deepcopy(base)
        pipeline.set_dotted(config, key, value)
        label = f"{key}={value}"
        results = suite.run_suite(scenarios, out_dir / label.replace("/", "_"), config, options)
        settings.append((label, results))
    data = {"key": key, "values": values, "columns": [c for c, _ in COLUMNS],
            "rows": [], "totals": []}
    for s in scenarios:
        for label, results in settings:
            r = next(x for x in results if x.name == s.name)
            row = {"scenario": s.name, "setting": label, "passed": r.passed, "error": r.error}
            row.update({c: suite.lookup(r.report, k) for c, k in COLUMNS})
            data["rows"].append(row)
    for label, results in settings:
        ok = [r.report for r in results if r.error is None]
        tot: dict = {"setting": label, "scenarios": len(results), "errors": len(results) - len(ok)}
        for name, figures in (suite.summary_figures(ok, COLUMNS) if ok else {}).items():
            tot[name] = {c: None if v is None else v if isinstance(v, int) else round(v, 4)
                         for c, v in figures.items()}
        data["totals"].append(tot)
    write_json_atomic(out_dir / "compare.json", data)
    write_text_atomic(out_dir / "compare.md", markdown(data) + "\n")
    return data


def markdown(data: dict) -> str:
    """The comparison as a Markdown table: rows scenario × setting, then per setting its
    ``combined`` and ``mean of scenarios`` rows (see :func:`suite.summary_figures`)."""
    cols = data["columns"]
    rows = []
    for row in data["rows"]:
        cells = ["ERROR"] * len(cols) if row["error"] else [suite.format_cell(row[c])
                                                             for c in cols]
        rows.append([row["scenario"], row["setting"], *cells])
    for tot in data["totals"]:
        for name in (suite.COMBINED, suite.MEAN):
            figures = tot.get(name, {})
            rows.append([f"**{name}**", tot["setting"],
                         *[suite.format_cell(figures.get(c)) for c in cols]])
    return markdown_table(["scenario", "setting", *cols], rows)
