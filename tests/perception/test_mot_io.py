"""The one MOT I/O module: writers, readers, the xyxy / xywh conversions, and the rule
that makes a replay exact (detections as their det.txt rows read back)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from perception.cli import main as perception_main
from perception.errors import InputError
from perception.mot_io import (
    as_recorded,
    detection_lines,
    gt_line,
    read_detections,
    read_dets,
    recorded_detections,
    track_lines,
    xywh_to_xyxy,
    xyxy_to_xywh,
)


def _random_dets(rng, n=40, dim=16):
    xy = rng.uniform(0, 600, (n, 2))
    wh = rng.uniform(1, 120, (n, 2))
    dets = np.concatenate([xy, xy + wh, rng.uniform(0, 1, (n, 1)),
                           rng.integers(0, 2, (n, 1))], axis=1).astype(np.float32)
    return dets, rng.normal(size=(n, dim)).astype(np.float32)


def test_box_conversions_invert_each_other():
    boxes = np.array([[1.5, 2.0, 11.5, 32.0], [0, 0, 0, 0]])
    assert np.array_equal(xyxy_to_xywh(boxes), [[1.5, 2.0, 10.0, 30.0], [0, 0, 0, 0]])
    assert np.array_equal(xywh_to_xyxy(xyxy_to_xywh(boxes)), boxes)


def test_writers_lay_out_the_documented_columns():
    dets = np.array([[10, 20, 40, 80, 0.91234, 1]], np.float32)
    assert detection_lines(3, dets) == ["3,-1,10.00,20.00,30.00,60.00,0.9123,2,-1,-1"]
    line = detection_lines(3, dets, np.array([[0.5, -0.25]], np.float32))[0]
    assert line.endswith(",2,-1,-1,0.5,-0.25")
    tracks = [SimpleNamespace(track_id=7, box=(1.0, 2.0, 4.5, 10.0))]
    assert track_lines(5, tracks) == ["5,7,1.00,2.00,3.50,8.00,1,-1,-1,-1"]
    assert gt_line(1, 4, (0, 0, 10, 20), 1, 0.5) == "1,4,0.00,0.00,10.00,20.00,1,2,0.5000"


def test_as_recorded_is_what_the_file_reads_back(tmp_path: Path):
    dets, feats = _random_dets(np.random.default_rng(0))
    path = tmp_path / "det.txt"
    path.write_text("\n".join(detection_lines(1, dets, feats)) + "\n")
    from_file = recorded_detections(read_detections(path))
    live = as_recorded(dets, feats)
    assert np.array_equal(live[0], from_file[0]) and np.array_equal(live[1], from_file[1])
    assert np.array_equal(live[1], feats)  # nine digits: float32 features exactly
    assert np.abs(live[0][:, :4] - dets[:, :4]).max() <= 0.0101  # x2 = x + w: two roundings
    assert np.array_equal(live[0][:, 5], dets[:, 5])
    # writing the read-back values again gives the same bytes (det.txt of a replay)
    assert detection_lines(1, *live) == detection_lines(1, dets, feats)


def test_as_recorded_without_features_and_without_rows():
    dets, _ = _random_dets(np.random.default_rng(1), n=3)
    recorded, feats = as_recorded(dets)
    assert feats is None and recorded.shape == (3, 6)
    empty, none = as_recorded(np.zeros((0, 6)))
    assert empty.shape == (0, 6) and none is None


@pytest.mark.parametrize("row, words", [
    ("1,-1,10,20,-3,40,0.9,-1,-1,-1", ["line 1", "'w' (column 5)", "-3", ">= 0"]),
    ("1,-1,10,20,3,-40,0.9,-1,-1,-1", ["line 1", "'h' (column 6)"]),
    ("1,-1,10,20,3,40,0.9,-1,-1,-1,nan", ["line 1", "feature 1", "finite"]),
    ("1,-1,10,20,3,40,0.9,1.5,-1,-1", ["line 1", "'class' (column 8)"]),
])
def test_perception_track_refuses_bad_detections(tmp_path: Path, capsys, row, words):
    det = tmp_path / "det.txt"
    det.write_text(row + "\n")
    with pytest.raises(InputError) as err:
        read_detections(det)
    assert all(w in str(err.value) for w in words), str(err.value)
    assert perception_main(["track", "--dets", str(det), "--out", str(tmp_path / "h.txt")]) == 2
    captured = capsys.readouterr().err
    assert "'" in captured and "Traceback" not in captured
    assert not (tmp_path / "h.txt").exists()


def test_both_readers_apply_the_same_rules(tmp_path: Path):
    det = tmp_path / "det.txt"
    det.write_text("1,-1,10,20,-3,40,0.9,-1,-1,-1\n")
    messages = []
    for read in (read_detections, read_dets):
        with pytest.raises(InputError) as err:
            read(det)
        messages.append(str(err.value))
    assert messages[0] == messages[1]
