"""`paddysim detector-misses`: one-to-one matching and the per-band tallies on hand-made
cases, and its refusal of a folder that `paddysim dataset` did not write."""

from __future__ import annotations

import json

import numpy as np
import pytest

from paddysim.cli import main
from paddysim.dataset.misses import match_image, object_rows, read_records, summarise


def _label(cls, x1, y1, x2, y2, vis=1.0, posture="stand", truncated=False) -> dict:
    return {"class_id": cls, "x1": x1, "y1": y1, "x2": x2, "y2": y2, "visibility": vis,
            "posture": posture, "truncated": truncated, "distance": 10.0, "actor_id": 1}


def test_one_detection_serves_one_object() -> None:
    gt = np.array([[0, 0, 0, 10, 40], [0, 2, 0, 12, 40], [1, 50, 50, 90, 80]], float)
    # one person box over both persons: it goes to the closer fit (IoU 1 with the first);
    # a detection of the wrong class does not count for the buffalo
    dets = np.array([[0, 0, 10, 40, 0.9, 0], [50, 50, 90, 80, 0.8, 0]], float)
    np.testing.assert_allclose(match_image(gt, dets), [1.0, 0.0, 0.0])
    # a box shifted by 2 px on a 10 × 40 box: IoU 8·40 / (2·400 − 320) = 2/3
    shifted = np.array([[2, 0, 12, 40, 0.9, 0]], float)
    np.testing.assert_allclose(match_image(gt[:1], shifted), [2 / 3])
    # below IoU 0.5 nothing matches
    far = np.array([[6, 0, 16, 40, 0.9, 0]], float)
    np.testing.assert_allclose(match_image(gt[:1], far), [0.0])
    assert match_image(gt, np.zeros((0, 6))).tolist() == [0.0, 0.0, 0.0]


def test_summary_splits_by_height_visibility_and_posture(tmp_path) -> None:
    labels = [_label(0, 0, 0, 10, 20, vis=0.3, posture="squat"),  # small, hidden: missed
              _label(0, 20, 0, 30, 40, vis=0.9),  # found exactly
              _label(0, 40, 0, 50, 80, vis=0.6, truncated=True)]  # found at IoU 2/3
    dets = np.array([[20, 0, 30, 40, 0.9, 0], [42, 0, 52, 80, 0.8, 0]], float)
    rows = object_rows([(tmp_path / "a.jpg", labels)], lambda _: dets)
    s = summarise(rows, ("person", "water_buffalo"))["person"]
    assert s["n"] == 3 and s["recall"] == pytest.approx(2 / 3, abs=1e-4)
    assert s["mIoU_matched"] == pytest.approx((1 + 2 / 3) / 2, abs=1e-4)
    assert s["by_height"]["<24"] == {"n": 1, "recall": 0.0, "mIoU_matched": None}
    assert s["by_height"]["24-64"]["recall"] == 1.0 and s["by_height"][">=64"]["n"] == 1
    assert s["by_visibility"]["0.25-0.5"]["recall"] == 0.0
    assert s["by_visibility"]["0.5-0.75"]["mIoU_matched"] == pytest.approx(2 / 3, abs=1e-4)
    assert s["by_posture"]["squat"]["recall"] == 0.0 and s["by_posture"]["stand"]["n"] == 2
    assert s["truncated"]["n"] == 1 and s["clear"]["n"] == 2 and s["clear"]["recall"] == 1.0
    assert summarise(rows, ("person", "water_buffalo"))["water_buffalo"]["n"] == 0


def test_records_come_from_the_episode_files(tmp_path) -> None:
    (tmp_path / "meta").mkdir()
    episode = {"images": [{"file": "images/000000.jpg", "labels": [_label(1, 1, 2, 30, 20)]}]}
    (tmp_path / "meta" / "episode-000000.json").write_text(json.dumps(episode))
    (tmp_path / "meta" / "settings.json").write_text("{}")  # not an episode: ignored
    [(path, labels)] = read_records(tmp_path)
    assert path == tmp_path / "images" / "000000.jpg" and labels[0]["class_id"] == 1


def test_a_folder_without_records_is_refused(tmp_path, capsys) -> None:
    (tmp_path / "images").mkdir()
    assert main(["detector-misses", "--weights", "assets/models/yolov3-paddy-lite.pt",
                 "--data", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert str(tmp_path) in err and "meta/episode-*.json" in err and "Traceback" not in err


def _folder_with_one_image(tmp_path):
    import cv2

    (tmp_path / "meta").mkdir()
    (tmp_path / "images").mkdir()
    cv2.imwrite(str(tmp_path / "images" / "000000.png"), np.zeros((48, 64, 3), np.uint8))
    episode = {"images": [{"file": "images/000000.png", "labels": [_label(0, 1, 2, 30, 40)]}]}
    (tmp_path / "meta" / "episode-000000.json").write_text(json.dumps(episode))
    weights = tmp_path / "w.pt"
    weights.write_bytes(b"not read: from_weights is replaced")
    return weights


def test_detector_settings_reach_the_detector(tmp_path, monkeypatch, capsys) -> None:
    """The detector is built by the stack builder, so `--set detector.*` applies (the
    torch runtime here: its constructor is the one this test replaces)."""
    from perception.detector import Detector

    seen = {}

    class Fake:
        def detect(self, rgb):
            seen["shape"] = rgb.shape
            return np.array([[1, 2, 30, 40, 0.9, 0]], float)

    def fake_from_weights(path, **kwargs):
        seen.update(path=str(path), **kwargs)
        return Fake()

    monkeypatch.setattr(Detector, "from_weights", staticmethod(fake_from_weights))
    weights = _folder_with_one_image(tmp_path)
    out = tmp_path / "misses.json"
    assert main(["detector-misses", "--weights", str(weights), "--data", str(tmp_path),
                 "--conf", "0.4", "--set", "detector.input_size=320x256",
                 "--set", "detector.box_merge=0", "--set", "detector.runtime=torch",
                 "--json", str(out)]) == 0
    assert seen["input_size"] == 320 and seen["input_height"] == 256
    assert seen["box_merge"] == 0 and seen["conf_threshold"] == 0.4 and seen["threads"] == 2
    assert seen["shape"] == (48, 64, 3)
    assert json.loads(out.read_text())["classes"]["person"]["recall"] == 1.0
    assert "person: n 1 recall 1.0" in capsys.readouterr().out


@pytest.mark.parametrize("item", ["tracker.max_age=3", "detector.input_size=abc",
                                  "detector.box_merge=2", "detector.kind=oracle", "nokey"])
def test_bad_detector_settings_exit_2(tmp_path, capsys, item) -> None:
    weights = _folder_with_one_image(tmp_path)
    assert main(["detector-misses", "--weights", str(weights), "--data", str(tmp_path),
                 "--set", item]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "--set" in err
