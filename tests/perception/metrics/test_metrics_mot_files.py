"""Reading MOTChallenge files: defaults, separators, and clear errors for bad rows."""

from __future__ import annotations

import numpy as np
import pytest

from perception.errors import InputError
from perception.metrics import read_dets, read_gt, read_tracks, score_files
from perception.mot_io import rows_from_array


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_gt_columns_and_defaults(tmp_path):
    path = write(tmp_path, "gt.txt", "1,3,10,20,30,40,1,2,0.5\n\n# comment\n2 3 11 21 30 40\n")
    gt = read_gt(path)
    assert gt.frame.tolist() == [1, 2] and gt.id.tolist() == [3, 3]
    np.testing.assert_allclose(gt.box[0], [10, 20, 30, 40])
    assert gt.active.tolist() == [1, 1] and gt.cls.tolist() == [2, -1]
    assert gt.visibility.tolist() == [0.5, -1.0] and gt.line.tolist() == [1, 4]


def test_tracks_and_dets(tmp_path):
    tr = read_tracks(write(tmp_path, "t.txt", "1,7,1.5,2.5,3,4,1,-1,-1,-1\n"))
    assert tr.id.tolist() == [7] and tr.conf.tolist() == [1.0] and tr.cls.tolist() == [-1]
    det = read_dets(write(tmp_path, "d.txt", "1,-1,1,2,3,4,0.7,-1,-1,-1,0.1,0.2,0.3\n"
                                             "1,-1,1,2,3,4,0.6,-1,-1,-1,0.1,0.2,0.3\n"))
    assert det.id.tolist() == [-1, -1] and det.conf.tolist() == [0.7, 0.6]


@pytest.mark.parametrize("text, field, line", [
    ("1,1,0,0,10,10,1,1,1\n0,1,0,0,10,10,1,1,1\n", "frame", 2),
    ("1.5,1,0,0,10,10,1,1,1\n", "frame", 1),
    ("1,x,0,0,10,10,1,1,1\n", "id", 1),
    ("1,1,0,0,-3,10,1,1,1\n", "w", 1),
    ("1,1,0,0,10,nan,1,1,1\n", "h", 1),
    ("1,1,0,0,10,10,0.5,1,1\n", "active", 1),
    ("1,1,0,0,10,10,1,person,1\n", "class", 1),
])
def test_bad_gt_rows_name_file_line_and_field(tmp_path, text, field, line):
    path = write(tmp_path, "gt.txt", text)
    with pytest.raises(InputError) as err:
        read_gt(path)
    msg = str(err.value)
    assert str(path) in msg and f"line {line}" in msg and f"'{field}'" in msg


def test_short_row_duplicate_id_and_missing_file(tmp_path):
    with pytest.raises(InputError, match=r"line 1: 4 fields"):
        read_tracks(write(tmp_path, "t.txt", "1,2,3,4\n"))
    with pytest.raises(InputError, match=r"line 3: id 5 occurs twice in frame 1 \(also on line 1\)"):
        read_tracks(write(tmp_path, "t2.txt", "1,5,0,0,1,1\n2,5,0,0,1,1\n1,5,0,0,1,1\n"))
    with pytest.raises(InputError, match="no such gt file"):
        read_gt(tmp_path / "missing.txt")
    with pytest.raises(InputError, match="<array>, line 1: field 'conf'"):
        rows_from_array(np.array([[1, 1, 0, 0, 1, 1, np.inf]]), "tracks")


def test_score_files_end_to_end(tmp_path):
    gt = write(tmp_path, "gt.txt", "".join(f"{f},1,0,0,10,20,1,1,1\n" for f in range(1, 5)))
    tr = write(tmp_path, "tr.txt", "".join(f"{f},{7 if f < 3 else 8},0,0,10,20,1,-1,-1,-1\n"
                                           for f in range(1, 5)))
    det = write(tmp_path, "det.txt", "".join(f"{f},-1,0,0,10,20,0.9,-1,-1,-1\n"
                                             for f in range(1, 4)))
    r = score_files(gt, tr, det)
    assert (r["tracking"]["IDSW"], r["tracking"]["MOTA"]) == (1, 0.75)
    assert r["detection"]["recall"] == 0.75 and r["detection"]["precision"] == 1.0
