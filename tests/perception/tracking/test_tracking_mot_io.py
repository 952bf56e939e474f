"""MOTChallenge files: round trip through `perception track`, and clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from tracking_slow_reference import SlowDeepSort

from perception.cli import main
from perception.errors import InputError
from perception.mot_io import read_detections, read_hypotheses
from perception.tracking.synthetic import random_sequence


def _det_rows(seed: int = 0, frames: int = 60) -> np.ndarray:
    rows = []
    for k, fr in enumerate(random_sequence(seed=seed, frames=frames, targets=5, dim=8), start=1):
        for r in fr:  # tlwh, conf, cls, feat -> frame,-1,x,y,w,h,conf,-1,-1,-1,feat
            rows.append(np.r_[k, -1, r[:4], r[4], -1, -1, -1, r[6:]])
    return np.array(rows)


def _write_txt(path: Path, rows: np.ndarray) -> None:
    path.write_text("\n".join(",".join(f"{v:.6f}" for v in r) for r in rows) + "\n")


def test_round_trip_text_and_npy_equal_reference(tmp_path: Path) -> None:
    rows = _det_rows()
    _write_txt(tmp_path / "det.txt", rows)
    np.save(tmp_path / "det.npy", read_detections(tmp_path / "det.txt"))
    assert (
        main(
            [
                "track",
                "--dets",
                str(tmp_path / "det.txt"),
                "--out",
                str(tmp_path / "a.txt"),
                "--preset",  # a parity run: the reference application's defaults
                "reference",
                "--min-confidence",
                "0.6",
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "track",
                "--dets",
                str(tmp_path / "det.npy"),
                "--out",
                str(tmp_path / "b.txt"),
                "--preset",
                "reference",
                "--min-confidence",
                "0.6",
            ]
        )
        == 0
    )
    text = (tmp_path / "a.txt").read_text()
    assert text == (tmp_path / "b.txt").read_text() and text
    first = text.splitlines()[0].split(",")
    assert first[6:] == ["1", "-1", "-1", "-1"] and len(first[2].split(".")[1]) == 2
    hyp = read_hypotheses(tmp_path / "a.txt")
    # Same rows as the plain reference re-implementation, to the file's two decimals.
    det = read_detections(tmp_path / "det.txt")
    slow = SlowDeepSort(min_confidence=0.6)
    expect = []
    for f in range(1, int(det[-1, 0]) + 1):
        fr = det[det[:, 0] == f]
        rows_f = np.c_[fr[:, 2:7], np.zeros(len(fr)), fr[:, 10:]]
        expect += [(f, i, *np.round(b, 2)) for i, b, _ in slow.frame(rows_f)]
    np.testing.assert_allclose(hyp[:, :6], np.array(expect), atol=0.0100001)
    np.testing.assert_array_equal(hyp[:, :2], np.array(expect)[:, :2])


def test_no_feature_columns_uses_a_constant_descriptor(tmp_path: Path) -> None:
    rows = _det_rows()[:, :10]
    _write_txt(tmp_path / "det.txt", rows)
    assert (
        main(
            [
                "track",
                "--dets",
                str(tmp_path / "det.txt"),
                "--out",
                str(tmp_path / "h.txt"),
                "--min-confidence",
                "0",
            ]
        )
        == 0
    )
    assert len(read_hypotheses(tmp_path / "h.txt")) > 50


@pytest.mark.parametrize(
    "line3, words",
    [
        ("3,-1,1,2,3,4,0.9,-1,-1", ["line 3", "9 fields", "10"]),
        ("3,-1,1,abc,3,4,0.9,-1,-1,-1", ["line 3", "'y' (column 4)", "'abc'"]),
        ("1,-1,1,2,3,4,0.9,-1,-1,-1", ["line 3", "frame 1 comes after frame 2"]),
        ("2.5,-1,1,2,3,4,0.9,-1,-1,-1", ["line 3", "'frame' (column 1)"]),
    ],
)
def test_bad_files_give_clear_errors(tmp_path: Path, line3: str, words: list[str], capsys) -> None:
    det = tmp_path / "det.txt"
    det.write_text("1,-1,1,2,3,4,0.9,-1,-1,-1\n2,-1,1,2,3,4,0.9,-1,-1,-1\n" + line3 + "\n")
    with pytest.raises(InputError) as err:
        read_detections(det)
    message = str(err.value)
    assert str(det) in message and all(w in message for w in words), message
    out = tmp_path / "out.txt"
    out.write_text("keep me")
    assert main(["track", "--dets", str(det), "--out", str(out)]) == 2
    assert out.read_text() == "keep me"  # nothing already written is lost
    assert "Traceback" not in capsys.readouterr().err


def test_bad_npy_and_missing_file(tmp_path: Path) -> None:
    np.save(tmp_path / "d.npy", np.zeros((3, 5)))
    with pytest.raises(InputError, match="at least 10 columns"):
        read_detections(tmp_path / "d.npy")
    with pytest.raises(InputError, match="no such detection file"):
        read_detections(tmp_path / "missing.txt")
