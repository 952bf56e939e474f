"""`paddysim score`: table, JSON keys, atomic write, exit codes."""

from __future__ import annotations

import json

import pytest

from paddysim.cli import main

TRACKING_KEYS = {"MOTA", "MOTP", "IDF1", "HOTA", "DetA", "AssA", "IDSW", "Frag", "FP", "FN",
                 "MT", "ML", "per_class"}
DETECTION_KEYS = {"mIoU", "mIoU_matched", "precision", "recall", "AP50", "per_class",
                  "per_distance"}


@pytest.fixture
def files(tmp_path):
    gt = tmp_path / "gt.txt"
    gt.write_text("".join(f"{f},1,0,0,10,20,1,1,1\n{f},2,50,0,10,20,1,2,1\n"
                          for f in range(1, 6)))
    tracks = tmp_path / "tracks.txt"
    tracks.write_text("".join(f"{f},{3 if f < 4 else 4},0.00,0.00,10.00,20.00,1,-1,-1,-1\n"
                              for f in range(1, 6)))
    dets = tmp_path / "det.txt"
    dets.write_text("".join(f"{f},-1,50,0,10,20,0.8,-1,-1,-1\n" for f in range(1, 6)))
    return gt, tracks, dets


def test_score_prints_table_and_writes_json(files, tmp_path, capsys):
    gt, tracks, dets = files
    out = tmp_path / "score.json"
    code = main(["score", "--gt", str(gt), "--tracks", str(tracks), "--dets", str(dets),
                 "--json", str(out)])
    assert code == 0
    table = capsys.readouterr().out
    assert "MOTA" in table and "water_buffalo" in table and "mIoU" in table
    data = json.loads(out.read_text())
    assert TRACKING_KEYS <= set(data["tracking"])
    assert DETECTION_KEYS <= set(data["detection"])
    assert set(data["tracking"]["per_class"]) == {"person", "water_buffalo"}
    assert data["tracking"]["IDSW"] == 1 and data["tracking"]["FN"] == 5
    assert data["detection"]["recall"] == 0.5
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")] == []


def test_no_dets_means_no_detection_section(files, tmp_path):
    gt, tracks, _ = files
    out = tmp_path / "s.json"
    assert main(["score", "--gt", str(gt), "--tracks", str(tracks), "--min-visibility", "0",
                 "--min-height", "0", "--json", str(out)]) == 0
    assert "detection" not in json.loads(out.read_text())


def test_bad_input_exits_2_with_message_and_keeps_old_json(files, tmp_path, capsys):
    gt, tracks, _ = files
    out = tmp_path / "s.json"
    out.write_text("old")
    tracks.write_text("1,3,0,0,ten,20,1,-1,-1,-1\n")
    code = main(["score", "--gt", str(gt), "--tracks", str(tracks), "--json", str(out)])
    assert code == 2
    err = capsys.readouterr().err
    assert "line 1" in err and "'w'" in err and str(tracks) in err and "Traceback" not in err
    assert out.read_text() == "old"
    assert main(["score", "--gt", str(tmp_path / "nope.txt"), "--tracks", str(tracks)]) == 2
    assert main(["score", "--gt", str(gt), "--tracks", str(gt), "--min-height", "-1"]) == 2
    missing = tmp_path / "no-such-folder" / "s.json"
    assert main(["score", "--gt", str(gt), "--tracks", str(gt), "--json", str(missing)]) == 2
