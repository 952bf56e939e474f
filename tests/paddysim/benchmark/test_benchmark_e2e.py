"""`paddysim benchmark` end to end on ground truth (no rendering): two cases, one seed."""

from __future__ import annotations

import json

import pytest

from paddysim.cli import main

CASES = "crossing_near_mid,free_empty_field"


def _run(out, *extra):
    return main(["benchmark", "--obs", "ground_truth", "--cases", CASES, "--seeds", "1",
                 "--backend", "serial", "--out", str(out), "--quiet", *extra])


@pytest.mark.slow
def test_writes_resumes_and_compares(tmp_path, capsys):
    out = tmp_path / "bench"
    assert _run(out) == 0
    report = json.loads((out / "benchmark.json").read_text())
    assert report["new_episodes"] == 2 and report["episodes"] == 2
    assert set(report["cases"]) == {"crossing_near_mid", "free_empty_field"}
    crossing = report["cases"]["crossing_near_mid"]
    assert crossing["collision_rate"] == 0.0 and crossing["detected_rate"] == 1.0
    # ground truth knows the farmer from the start: about 14 m ahead of the front
    assert 10.0 < crossing["first_detection_range_m"] < 15.0
    assert crossing["stop_time_s"] > 0  # stop_until_clear waits for the crossing
    free = report["cases"]["free_empty_field"]
    assert free["needless_stop_rate"] == 0.0 and free["time_lost_s"] == 0.0
    assert report["overall"]["safety"] == 1.0 and report["overall"]["efficiency"] == 1.0
    assert report["latency"]["applied_latency_s"] == 0.0
    assert (out / "summary.md").read_text().startswith("# Hazard benchmark v1")
    assert len((out / "episodes.jsonl").read_text().splitlines()) == 2
    printed = capsys.readouterr().out
    assert "| crossing_near_mid | hazard | 1 |" in printed

    # the same command again: nothing new runs, the same figures come out
    assert _run(out) == 0
    again = json.loads((out / "benchmark.json").read_text())
    assert again["new_episodes"] == 0 and again["cases"] == report["cases"]
    assert len((out / "episodes.jsonl").read_text().splitlines()) == 2

    # against itself: no regression; against a baseline that saw the farmer 5 m farther
    # and never collided on a case that now collides: exit 1, both named
    assert _run(out, "--baseline", str(out / "benchmark.json")) == 0
    better = json.loads((out / "benchmark.json").read_text())
    better["cases"]["crossing_near_mid"]["first_detection_range_m"] += 5.0
    (tmp_path / "better.json").write_text(json.dumps(better))
    capsys.readouterr()
    assert _run(out, "--baseline", str(tmp_path / "better.json")) == 1
    assert "crossing_near_mid: first-detection range fell" in capsys.readouterr().out

    # bad input: exit 2, and nothing already written is lost
    (tmp_path / "bad.json").write_text('{"cases": {"x": {"collision_rate": "high"}}}')
    assert _run(out, "--baseline", str(tmp_path / "bad.json")) == 2
    assert _run(out, "--latency", "100") == 2  # another configuration in the same --out
    assert json.loads((out / "benchmark.json").read_text())["episodes"] == 2


def test_bad_flags_are_input_errors(tmp_path, capsys):
    for extra in (["--latency", "soon"], ["--seeds", "0"], ["--cases", "nope"],
                  ["--version", "v0"], ["--policy", "drive_fast"],
                  ["--baseline", str(tmp_path / "missing.json")]):
        assert _run(tmp_path / "b", *extra) == 2, extra
    assert "argument --latency" in capsys.readouterr().err
