"""Suite summaries and ``suite --compare`` give ``combined`` (counts first) and
``mean of scenarios`` figures beside the per-scenario ones."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from paddysim.evaluation import compare, suite
from paddysim.loop import runner
from perception.metrics import score_arrays


def _report(frames: int, tracked: int, switch_at: int | None = None) -> dict:
    """One object seen on ``frames`` frames, tracked on the first ``tracked`` of them (the
    track id changing at ``switch_at``)."""
    gt, tracks = [], []
    for f in range(1, frames + 1):
        gt.append([f, 1, 10.0 * f, 50, 40, 80, 1, 1, 1.0])
        if f <= tracked:
            tid = 2 if switch_at is not None and f >= switch_at else 1
            tracks.append([f, tid, 10.0 * f + 1, 51, 40, 80, 1, -1, -1, -1])
    report = score_arrays(np.array(gt), np.array(tracks).reshape(-1, 10))
    report["timing"] = {"e2e_fps": 20.0, "track_ms": 1.5}
    return report


LONG = _report(40, 40, switch_at=30)   # IDF1 30/40
SHORT = _report(4, 1)                  # IDF1 1 / (1 + 0.5 * 3)


def _results() -> list[suite.ScenarioResult]:
    return [suite.ScenarioResult("long", LONG), suite.ScenarioResult("short", SHORT),
            suite.ScenarioResult("crashed", {}, error="RuntimeError: boom")]


def test_summary_figures_combined_and_mean() -> None:
    figs = suite.summary_figures([LONG, SHORT], suite.TABLE_KEYS)
    idtp = LONG["tracking"]["IDTP"] + SHORT["tracking"]["IDTP"]
    idfn = LONG["tracking"]["IDFN"] + SHORT["tracking"]["IDFN"]
    idfp = LONG["tracking"]["IDFP"] + SHORT["tracking"]["IDFP"]
    assert figs["combined"]["IDF1"] == pytest.approx(idtp / (idtp + 0.5 * idfn + 0.5 * idfp))
    assert figs["mean of scenarios"]["IDF1"] == pytest.approx(
        (LONG["tracking"]["IDF1"] + SHORT["tracking"]["IDF1"]) / 2)
    assert figs["combined"]["IDF1"] > figs["mean of scenarios"]["IDF1"] + 0.05
    assert figs["combined"]["IDSW"] == 1
    assert figs["combined"]["mIoU"] is None and figs["combined"]["FPS"] is None
    assert figs["mean of scenarios"]["FPS"] == 20.0
    # a report without counts cannot be combined, only averaged
    bare = {"tracking": {k: v for k, v in SHORT["tracking"].items() if k != "counts"}}
    figs = suite.summary_figures([LONG, bare], suite.TABLE_KEYS)
    assert figs["combined"]["IDF1"] is None and figs["mean of scenarios"]["IDF1"] is not None


def test_suite_table_and_summary_json(tmp_path) -> None:
    results = _results()
    text = suite.table(results).splitlines()
    assert text[-2].startswith("combined ") and text[-1].startswith("mean of scenarios ")
    md = suite.table(results, markdown=True).splitlines()
    assert md[1] == "|---|---|---|---|---|---|---|---|---|"
    assert md[-2].startswith("| combined | - | - | ") and md[-2].endswith(" | - |  |")
    assert md[-1].startswith("| mean of scenarios | ")
    suite.write_outputs(results, tmp_path, None)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["combined"]["IDSW"] == 1
    assert summary["mean of scenarios"]["IDF1"] == pytest.approx(
        (LONG["tracking"]["IDF1"] + SHORT["tracking"]["IDF1"]) / 2)
    assert "| combined |" in (tmp_path / "summary.md").read_text()


def test_compare_totals(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(suite, "run_suite", lambda *a, **k: _results())
    scenarios = [SimpleNamespace(name=n) for n in ("long", "short", "crashed")]
    data = compare.run_compare(scenarios, tmp_path, {"tracker": {"max_age": 30}},
                               runner.RunOptions(), "tracker.max_age", [30])
    tot = data["totals"][0]
    assert tot["errors"] == 1 and tot["scenarios"] == 3
    assert tot["combined"]["IDSW"] == 1 and tot["combined"]["track ms"] is None
    assert tot["mean of scenarios"]["track ms"] == 1.5
    assert tot["combined"]["IDF1"] == round(
        suite.summary_figures([LONG, SHORT], compare.COLUMNS)["combined"]["IDF1"], 4)
    md = (tmp_path / "compare.md").read_text().splitlines()
    assert md[-2].startswith("| **combined** | tracker.max_age=30 | 1 | ")
    assert md[-1].startswith("| **mean of scenarios** | tracker.max_age=30 | ")
    assert json.loads((tmp_path / "compare.json").read_text())["totals"] == data["totals"]
