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


@pytest.mark.slow
def test_on_rendered_tracks_recall_condition_and_thumbnail_same_bytes_twice(tmp_path):
    """Real tracks (rendered frames, the oracle detector, deep SORT): the row carries the
    recall over the frames the farmer showed in, the case's condition, and a thumbnail of
    the critical moment; a second run writes the same row and the same JPEG bytes."""
    outs = [tmp_path / "a", tmp_path / "b"]
    for out in outs:
        assert main(["benchmark", "--cases", "overcast_near_crossing", "--seeds", "1",
                     "--detector", "oracle", "--backend", "serial", "--out", str(out),
                     "--quiet"]) == 0
    rows = [json.loads((o / "episodes.jsonl").read_text()) for o in outs]
    row = rows[0]
    assert row["status"] == "ok" and row["condition"] == "overcast"
    assert row["visible_frames"] > 20 and 0 < row["detected_frames"] <= row["visible_frames"]
    assert row["recall"] == round(row["detected_frames"] / row["visible_frames"], 4)
    assert row["thumbnail"] == "overcast_near_crossing-seed0.jpg"
    thumbs = [(o / "thumbnails" / row["thumbnail"]).read_bytes() for o in outs]
    assert thumbs[0][:2] == b"\xff\xd8" and thumbs[0] == thumbs[1]
    volatile = ("wall_s", "perception_ms_median", "thumbnail_path")
    assert {k: v for k, v in rows[0].items() if k not in volatile} == \
        {k: v for k, v in rows[1].items() if k not in volatile}
    report = json.loads((outs[0] / "benchmark.json").read_text())
    assert report["by_condition"]["overcast"]["recall"] == row["recall"]
    page = (outs[0] / "report.html").read_text()
    assert "Critical moments" in page and "data:image/jpeg;base64," in page
