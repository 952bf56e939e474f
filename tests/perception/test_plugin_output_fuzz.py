"""A corpus of broken plug-in outputs: each is caught on the frame it appears, exits 2 from
the command line with one paragraph naming the plug-in, the frame and the column (or the
shape or type at fault), and never a traceback.

Every case runs ``perception track-video`` in-process on a three-frame 32×32 video; the
plug-in answers well on frame 1 and badly from frame 2 on."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from perception.cli import main as perception_main
from perception.plugin_adapters import check_detections, normalise_tracks
from perception.tracking.registry import PluginError

GOOD_ROW = "[[4.0, 4.0, 20.0, 28.0, 0.9, 0.0]]"

# (what detect() returns from frame 2 on, a fragment the message must hold)
DETECTOR_CASES = [
    ("[[np.nan, 4, 20, 28, 0.9, 0]]", "(column 1, x1)"),
    ("[[4, np.nan, 20, 28, 0.9, 0]]", "(column 2, y1)"),
    ("[[4, 4, np.inf, 28, 0.9, 0]]", "(column 3, x2)"),
    ("[[4, 4, 20, -np.inf, 0.9, 0]]", "(column 4, y2)"),
    ("[[4, 4, 20, 28, np.nan, 0]]", "(column 5, score)"),
    ("[[4, 4, 20, 28, 0.9, np.nan]]", "(column 6, class_id)"),
    ("[[4, 4, 1e39, 28, 0.9, 0]]", "(column 3, x2)"),
    ("[[30, 4, 20, 28, 0.9, 0]]", "(column 3, x2)"),
    ("[[4, 30, 20, 28, 0.9, 0]]", "(column 4, y2)"),
    ("[[4, 4, 20, 28, 0.9, 0], [30, 4, 20, 28, 0.9, 1]]", "in row 2 (column 3, x2)"),
    ("[[4, 4, 20, 28, 2.0, 0]]", "(column 5, score)"),
    ("[[4, 4, 20, 28, -0.1, 0]]", "(column 5, score)"),
    ("np.array([[4, 4, 20, 28, 1.5, 0]], np.float32)", "(column 5, score)"),
    ("[[4, 4, 20, 28, 0.9, 7]]", "(column 6, class_id)"),
    ("[[4, 4, 20, 28, 0.9, -1]]", "(column 6, class_id)"),
    ("[[4, 4, 20, 28, 0.9, 0.5]]", "(column 6, class_id)"),
    ("[[4, 4, 20, 28, 0.9, 2]]", "(column 6, class_id)"),
    ("[[4, 4, 20, 28, 0.9, 1.0000001]]", "(column 6, class_id)"),
    ("[[4, 4, 20, 28, 0.9, np.inf]]", "(column 6, class_id)"),
    ("[[4, 4, 20, 28, 0.9]]", "shape (1, 5)"),
    ("[[4, 4, 20, 28, 0.9, 0, 1]]", "shape (1, 7)"),
    ("[4, 4, 20, 28, 0.9, 0]", "shape (6,)"),
    ("[[[4, 4, 20, 28, 0.9, 0]]]", "shape (1, 1, 6)"),
    ("0", "shape ()"),
    ("np.zeros((0, 5))", "shape (0, 5)"),
    ("[['a', 'b', 'c', 'd', 'e', 'f']]", "not an array of numbers"),
    ("[['4', '4', '20', '28', '0.9', '0']]", "not an array of numbers"),
    ("'boxes'", "returned str"),
    ("b'boxes'", "returned bytes"),
    ("None", "returned None"),
    ("{'boxes': []}", "returned dict"),
    ("[[4, 4, 20], [4, 4]]", "not an array of numbers"),
    ("np.ones((1, 6), bool)", "of bool"),
    ("np.ones((1, 6), complex)", "of complex128"),
    ("[[4, 4, 20, 28, None, 0]]", "not an array of numbers"),
    ("object()", "returned object"),
]

# (what update() returns from frame 2 on, a fragment the message must hold); the detector
# gives one good box each frame
TRACKER_CASES = [
    ("[{'track_id': 2.5, 'box': [4, 4, 20, 28]}]", "track_id 2.5"),
    ("[{'track_id': '3', 'box': [4, 4, 20, 28]}]", "track_id '3'"),
    ("[{'track_id': -1, 'box': [4, 4, 20, 28]}]", "track_id -1"),
    ("[{'track_id': None, 'box': [4, 4, 20, 28]}]", "track_id None"),
    ("[{'track_id': True, 'box': [4, 4, 20, 28]}]", "track_id True"),
    ("[{'track_id': 2 ** 60, 'box': [4, 4, 20, 28]}]", "track_id 1152921504606846976"),
    ("[{'track_id': 1, 'box': [np.nan, 4, 20, 28]}]", "non-finite box x1"),
    ("[{'track_id': 1, 'box': [4, 4, 20, np.inf]}]", "non-finite box y2"),
    ("[{'track_id': 1, 'box': [30, 4, 20, 28]}]", "box x2 = 20.0 < x1 = 30.0"),
    ("[{'track_id': 1, 'box': [4, 30, 20, 28]}]", "box y2 = 28.0 < y1 = 30.0"),
    ("[{'track_id': 1, 'box': [4, 4, 20]}]", "with box [4, 4, 20]"),
    ("[{'track_id': 1, 'box': ['a', 4, 20, 28]}]", "with box ['a'"),
    ("[{'track_id': 1, 'box': [4, 4, 20, 28]}, {'track_id': 1, 'box': [5, 5, 9, 9]}]",
     "track_id 1 twice"),
    ("[{'track_id': 1, 'box': [4, 4, 20, 28], 'class_id': 7}]", "class_id 7"),
    ("[{'track_id': 1, 'box': [4, 4, 20, 28], 'class_id': 0.5}]", "class_id 0.5"),
    ("np.zeros((1, 4))", "shape (1, 4)"),
    ("np.array([['1', '4', '4', '20', '28']])", "shape (1, 5) (<U2)"),
    ("np.array([[1, 30, 4, 20, 28]])", "box x2 = 20.0 < x1 = 30.0"),
    ("'tracks'", "returned str"),
    ("42", "returned int"),
    ("[object()]", "object items"),
]


def _plugin(tmp_path: Path, method: str, bad: str, good: str) -> Path:
    path = tmp_path / "plug.py"
    args = "self, image" if method == "detect" else "self, boxes, features, image"
    path.write_text(
        "import numpy as np\n"
        "class P:\n"
        "    frames = 0\n"
        f"    def {method}({args}):\n"
        "        self.frames += 1\n"
        f"        return {good} if self.frames == 1 else {bad}\n"
        "def make(config):\n"
        "    return P()\n")
    return path


def _track_video(video: Path, out: Path, *flags: str) -> int:
    return perception_main(["track-video", str(video), "--out", str(out), "--encoder",
                            "constant", "--threads", "1", *flags])


def _assert_named(err: str, plugin: Path, fragment: str) -> None:
    assert "Traceback" not in err, err
    assert f"{plugin}:make" in err and "on frame 2" in err, err
    assert fragment in err, err
    assert len(err.strip().splitlines()) == 1, err  # one paragraph


@pytest.mark.parametrize("bad, fragment", DETECTOR_CASES)
def test_a_broken_detector_output_exits_2_naming_plugin_frame_and_column(
        tmp_path, capsys, video, bad, fragment):
    plugin = _plugin(tmp_path, "detect", bad, GOOD_ROW)
    code = _track_video(video, tmp_path / "out", "--detector", f"python:{plugin}:make",
                        "--tracker", "none")
    err = capsys.readouterr().err
    assert code == 2, err
    _assert_named(err, plugin, fragment)
    assert "detector plug-in" in err
    assert not (tmp_path / "out").exists()  # nothing half-written, no staging left
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("bad, fragment", TRACKER_CASES)
def test_a_broken_tracker_output_exits_2_naming_plugin_frame_and_field(
        tmp_path, capsys, video, bad, fragment):
    detector = tmp_path / "det.py"
    detector.write_text("import numpy as np\nclass D:\n    def detect(self, image):\n"
                        f"        return np.array({GOOD_ROW})\ndef make(config):\n"
                        "    return D()\n")
    plugin = _plugin(tmp_path, "update", bad, "[{'track_id': 1, 'box': [4, 4, 20, 28]}]")
    code = _track_video(video, tmp_path / "out", "--detector", f"python:{detector}:make",
                        "--tracker", f"python:{plugin}:make")
    err = capsys.readouterr().err
    assert code == 2, err
    _assert_named(err, plugin, fragment)
    assert "tracker plug-in" in err


@pytest.mark.parametrize("good", [
    "[]", "np.zeros((0, 6))", "np.zeros((0, 6), np.float32)", "[[4, 4, 4, 4, 0.0, 1]]",
    "[[4, 4, 20, 28, 1.0, 1.0]]", "np.array([[4, 4, 20, 28, 1, 0]], np.int64)",
])
def test_well_formed_detector_outputs_pass_unchanged(good):
    out = check_detections(eval(good, {"np": np}), "p", 1)  # noqa: S307 - the test's own literals
    assert out.dtype == np.float32 and out.ndim == 2 and out.shape[1] == 6
    assert np.array_equal(out, np.asarray(eval(good, {"np": np}), np.float32).reshape(-1, 6))  # noqa: S307


def test_well_formed_tracker_outputs_pass():
    tracks = normalise_tracks([{"id": 3, "box": [1, 2, 3, 4], "class_id": 1},
                               {"track_id": 4.0, "box": np.array([1, 2, 1, 2])}], "p", 5)
    assert [(t.track_id, t.box, t.class_id) for t in tracks] == [
        (3, (1.0, 2.0, 3.0, 4.0), 1), (4, (1.0, 2.0, 1.0, 2.0), -1)]
    assert normalise_tracks(None, "p", 1) == []
    with pytest.raises(PluginError, match="tracker plug-in p: update.. returned track_id 4 "
                                          "twice on frame 9"):
        normalise_tracks(np.array([[4, 1, 2, 3, 4], [4, 1, 2, 3, 4]]), "p", 9)


def test_the_corpus_is_large_enough():
    assert len(DETECTOR_CASES) + len(TRACKER_CASES) >= 30
