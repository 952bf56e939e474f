"""Runs record which stack they ran and warn when the tracker drops its detections.

A plug-in detector (a file written here) scores every box 0.50–0.59; ByteTrack's defaults
(first association from 0.6, new tracks from 0.7) then start no track, silently until
now: the run prints one warning line naming both settings and records it in report.json;
with the suggested values the same run tracks and does not warn. report.json's
``perception.settings`` names each plug-in with its file's fingerprint and its checked
options, and a replay records its tracker plug-in too.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from paddysim.loop import pipeline, replay, runner
from paddysim.scenario import load_scenario
from perception.errors import InputError
from perception.plugins import plugin_record, stack_label

DETECTOR = '''
import numpy as np
from perception.settings import Setting

OPTIONS = {"low": Setting("float", 0.5, "the lowest score", minimum=0.0, maximum=0.9),
           "side": Setting("int", 40, "box width", "px", minimum=1, maximum=400)}


class Fixed:
    """One still box a frame, scoring low, low + 0.01 ... low + 0.09 in turn."""

    def __init__(self, options):
        self.low, self.side, self.k = options["low"], options["side"], 0

    def detect(self, image):
        self.k += 1
        score = self.low + 0.01 * (self.k % 10)
        return np.array([[100, 100, 100 + self.side, 200, score, 0]], np.float32)


def make(config):
    return Fixed(config["options"])
'''

TRACKER = '''
class Echo:
    def update(self, boxes, features, image):
        return [{"track_id": i + 1, "box": b[:4]} for i, b in enumerate(boxes)]


def make(config):
    return Echo()
'''

FRAMES = 12
OPTIONS = runner.RunOptions(frames=FRAMES, video=False, progress=False, plots=False)


@pytest.fixture
def plugin_dir(tmp_path: Path) -> Path:
    (tmp_path / "low_scores.py").write_text(DETECTOR)
    (tmp_path / "echo_tracker.py").write_text(TRACKER)
    return tmp_path


def _config(plugin_dir: Path, **tracker) -> dict:
    return {"detector": {"kind": f"python:{plugin_dir / 'low_scores.py'}:make",
                         "options": {"side": 30}},
            "tracker": {"kind": "bytetrack", **tracker}}


def _run(config: dict, out: Path) -> dict:
    scenario = load_scenario("crossing_farmer")
    return runner.run(scenario, out, OPTIONS, pipeline.build(config, scenario.seed))


def test_bytetrack_defaults_on_a_low_scoring_plugin_warn_and_the_hint_cures_it(
        plugin_dir, tmp_path, capsys):
    report = _run(_config(plugin_dir), tmp_path / "defaults")
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if "warning" in line]
    assert len(lines) == 1 and lines[0].startswith("paddysim: warning: tracker bytetrack "
                                                   "drops almost every detection: ")
    (warning,) = report["warnings"]
    assert lines[0] == f"paddysim: warning: {warning}"
    assert "tracker.high_confidence 0.6 (for the first association, the one that starts " \
           "tracks) is above all and tracker.new_track_confidence 0.7 (to start a track) " \
           f"is above all of the {FRAMES} detection scores" in warning
    assert "range 0.50–0.59); it output 0 track boxes" in warning
    assert warning.endswith("--set tracker.high_confidence=0.5 "
                            "--set tracker.new_track_confidence=0.5")
    assert (tmp_path / "defaults" / "tracks.txt").read_text() == ""
    saved = json.loads((tmp_path / "defaults" / "report.json").read_text())
    assert saved["warnings"] == [warning]

    cured = _run(_config(plugin_dir, high_confidence=0.5, new_track_confidence=0.5),
                 tmp_path / "cured")
    assert cured["warnings"] == [] and "warning" not in capsys.readouterr().err
    # n_init 3: one id from the third frame on
    tracks = (tmp_path / "cured" / "tracks.txt").read_text().splitlines()
    assert len(tracks) == FRAMES - 2 and {t.split(",")[1] for t in tracks} == {"1"}


def test_a_run_records_each_plugin_with_its_fingerprint_and_checked_options(
        plugin_dir, tmp_path):
    config = _config(plugin_dir, kind=f"python:{plugin_dir / 'echo_tracker.py'}:make")
    report = _run(config, tmp_path / "run")
    settings = report["perception"]["settings"]
    detector = settings["detector"]
    source = plugin_dir / "low_scores.py"
    assert detector["kind"] == f"python:{source}:make" and detector["weights"] is None
    assert detector["options"] == {"side": 30}  # as given: existing keys unchanged
    assert detector["plugin"] == {
        "spec": f"python:{source}:make", "name": "low_scores.py:make",
        "file": str(source.resolve()),
        "sha256": hashlib.sha256(source.read_bytes()).hexdigest()[:16],
        "options": {"low": 0.5, "side": 30}}  # the factory's: defaults filled in
    assert settings["tracker"]["plugin"]["name"] == "echo_tracker.py:make"
    assert "plugin" not in settings["encoder"]  # the built-in encoder (auto)
    assert report["warnings"] == []  # the echo tracker keeps every box

    # a replay keeps the recorded detector's record and records its own tracker plug-in
    replayed = replay.replay_run(tmp_path / "run", tmp_path / "replay",
                                 pipeline.merge_config(config), runner.RunOptions(
                                     progress=False, plots=False))
    again = replayed["perception"]["settings"]
    assert again["detector"]["plugin"] == detector["plugin"]
    assert again["tracker"]["plugin"] == settings["tracker"]["plugin"]


def test_the_fingerprint_follows_the_bytes_and_bad_options_are_refused(plugin_dir):
    spec = f"python:{plugin_dir / 'low_scores.py'}:make"
    first = plugin_record(spec, {"options": {}}, "detector.kind")
    copy = plugin_dir / "copy" / "low_scores.py"
    copy.parent.mkdir()
    copy.write_text(DETECTOR)
    assert plugin_record(f"python:{copy}:make", {}, "detector.kind")["sha256"] == \
        first["sha256"]
    copy.write_text(DETECTOR + "\n# edited\n")
    edited = plugin_record(f"python:{copy}:make", {}, "detector.kind")
    assert edited["sha256"] != first["sha256"] and edited["name"] == first["name"]
    assert stack_label(first) == f"low_scores.py:make@{first['sha256']}"
    with pytest.raises(InputError, match="detector.options.low"):
        pipeline.recorded_settings(pipeline.merge_config(
            {"detector": {"kind": spec, "options": {"low": 2.0}}}))


def test_an_onnx_detector_is_recorded_by_its_file(tmp_path):
    model = tmp_path / "any.onnx"
    model.write_bytes(b"not really a model")
    settings = pipeline.recorded_settings(pipeline.merge_config(
        {"detector": {"kind": f"onnx:{model}"}}))
    assert settings["detector"]["plugin"] == {
        "spec": f"onnx:{model}", "name": "any.onnx", "file": str(model.resolve()),
        "sha256": hashlib.sha256(b"not really a model").hexdigest()[:16]}


def test_an_encoder_plugin_the_tracker_does_not_read_is_not_imported():
    settings = pipeline.recorded_settings(pipeline.merge_config(
        {"detector": {"kind": "oracle"}, "tracker": {"kind": "bytetrack"},
         "encoder": {"kind": "python:no_such_module_xyz:make"}}))
    assert all("plugin" not in settings[g] for g in ("detector", "encoder", "tracker"))
