"""Sweeps tell stacks apart: the plug-in identity columns a row takes from its report, how
summary.md groups by them (or shows them beside the groups they follow from), and the
runs whose report warned."""

from __future__ import annotations

from paddysim.sweep.results import column_order, figures_from_report
from paddysim.sweep.summary import split_stack_columns, write_summary

DET_A = {"spec": "python:a.py:make", "name": "a.py:make", "file": "/x/a.py",
         "sha256": "00112233aabbccdd", "options": {"low": 0.5, "side": 30}}
DET_B = {**DET_A, "sha256": "ffeeddcc99887766", "options": {}}


def _report(plugin: dict | None, warnings: list[str] | None = None) -> dict:
    detector = {"kind": "python:a.py:make", "weights": None}
    if plugin is not None:
        detector["plugin"] = plugin
    report = {"frames": 10, "detection": {"mIoU": 0.5}, "tracking": {"IDF1": 0.25},
              "perception": {"settings": {"detector": detector, "tracker": {"kind": "sort"}}}}
    if warnings is not None:
        report["warnings"] = warnings
    return report


def test_a_row_takes_the_stack_identity_and_warnings_from_its_report():
    row = figures_from_report(_report(DET_A, ["tracker sort drops almost every detection"]))
    assert row["stack.detector"] == "a.py:make@00112233aabbccdd"
    assert row["stack.detector.options"] == '{"low":0.5,"side":30}'
    assert "stack.tracker" not in row  # a built-in: nothing to add
    assert row["warnings"] == "tracker sort drops almost every detection"
    row = figures_from_report(_report(DET_B, []))
    assert "stack.detector.options" not in row and row["warnings"] == ""
    # a stack of built-ins (and an older report) adds no column
    plain = figures_from_report(_report(None))
    assert not [k for k in plain if k.startswith("stack.")] and "warnings" not in plain


def _rows(kinds: list[str], stacks: list[str], idf1: list[float]) -> list[dict]:
    return [{"run_key": f"r{i}", "scenario": "s", "seed": str(i), "detector.kind": k,
             "stack.detector": st, "IDF1": str(v), "status": "ok", "warnings": ""}
            for i, (k, st, v) in enumerate(zip(kinds, stacks, idf1, strict=True))]


def test_an_identity_the_swept_kind_determines_is_shown_not_grouped_by(tmp_path):
    rows = _rows(["python:a.py:make", "python:a.py:make", "python:b.py:make"],
                 ["a.py:make@0011", "a.py:make@0011", "b.py:make@ff00"], [0.2, 0.4, 0.8])
    columns = column_order(["detector.kind", "stack.detector"])
    assert split_stack_columns(rows, ["detector.kind", "stack.detector"]) == \
        (["detector.kind"], ["stack.detector"])
    text = write_summary(tmp_path, columns, rows).read_text()
    assert "| detector.kind | stack.detector | runs | mIoU |" in text
    assert "| python:a.py:make | a.py:make@0011 | 2 |" in text
    assert "## By stack.detector" not in text and "Settings common" not in text
    assert "| 0.300 ± 1.271 |" in text  # IDF1 of a: mean 0.3, t(0.975, 1) · 0.1414 / √2


def test_an_edited_plugin_file_is_another_group_under_one_spec(tmp_path):
    rows = _rows(["python:a.py:make"] * 3, ["a.py:make@0011", "a.py:make@0011",
                                            "a.py:make@9999"], [0.2, 0.4, 0.8])
    rows[2]["warnings"] = "tracker bytetrack drops almost every detection: …"
    columns = column_order(["detector.kind", "stack.detector"])
    text = write_summary(tmp_path, columns, rows).read_text()
    assert "Settings common to all runs: `detector.kind=python:a.py:make`" in text
    assert "| stack.detector | runs |" in text
    assert "| a.py:make@0011 | 2 |" in text and "| a.py:make@9999 | 1 |" in text
    assert "## Warnings (1 of 3 finished runs)" in text
    assert "| r2 | tracker bytetrack drops almost every detection: … |" in text
