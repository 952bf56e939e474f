"""A tracker whose thresholds drop almost every detection warns: the gates each built-in
tracker applies (nulls resolved to the variant's defaults) and the warning lines, on
hand-made score distributions."""

from __future__ import annotations

import numpy as np
import pytest

from perception.build import default_config
from perception.tracking.registry import detection_gates, threshold_warnings


def _tracker(kind: str, **changes) -> dict:
    return {**default_config()["tracker"], "kind": kind, **changes}


def _warn(config: dict, scores, heights=None, frames=None, n_tracks: int = 0) -> list[str]:
    scores = np.asarray(scores, float)
    heights = np.full(len(scores), 40.0) if heights is None else np.asarray(heights, float)
    frames = np.arange(1, len(scores) + 1) if frames is None else np.asarray(frames)
    return threshold_warnings(config, scores, heights, frames, n_tracks)


def test_the_gates_are_the_values_the_tracker_is_built_with():
    gates = {g.key: g.value for g in detection_gates("bytetrack", _tracker("bytetrack"))}
    # min_confidence from the schema (0.3); the two nulls: ByteTrackConfig's 0.6 and 0.7
    assert gates == {"min_confidence": 0.3, "high_confidence": 0.6, "new_track_confidence": 0.7}
    # sort starts tracks from min_confidence when new_track_confidence is null
    assert {g.key: g.value for g in detection_gates("sort", _tracker("sort",
                                                                     min_confidence=0.45))} \
        == {"min_confidence": 0.45, "new_track_confidence": 0.45}
    assert [g.key for g in detection_gates("deepsort", _tracker("deepsort"))] == \
        ["min_confidence", "min_detection_height"]
    assert detection_gates("python:x.py:make", _tracker("python:x.py:make")) == []
    assert detection_gates("none", _tracker("none")) == []


def test_bytetrack_defaults_on_scores_of_half_warn_once_naming_both_settings():
    # 20 scores 0.50, 0.51 … 0.59 (twice): all below 0.6 and 0.7, none below 0.3
    scores = np.tile(np.round(np.arange(0.50, 0.595, 0.01), 2), 2)
    lines = _warn(_tracker("bytetrack"), scores)
    assert lines == [
        "tracker bytetrack drops almost every detection: tracker.high_confidence 0.6 (for "
        "the first association, the one that starts tracks) is above all and "
        "tracker.new_track_confidence 0.7 (to start a track) is above all of the 20 "
        "detection scores (median 0.55, range 0.50–0.59); it output 0 track boxes. Lower "
        "them, e.g. --set tracker.high_confidence=0.5 --set tracker.new_track_confidence=0.5"]
    # the suggestion cures it
    assert _warn(_tracker("bytetrack", high_confidence=0.5, new_track_confidence=0.5),
                 scores, n_tracks=15) == []


def test_the_share_is_strict_and_counts_95_percent():
    # 19 of 20 below 0.8, one exactly at it (passes): 95 % -> warns
    scores = [0.5] * 19 + [0.8]
    (line,) = _warn(_tracker("deepsort", min_confidence=0.8), scores, n_tracks=3)
    assert "tracker.min_confidence 0.8 (to be kept) is above 95 % of the 20 detection " \
           "scores (median 0.50, range 0.50–0.80); it output 3 track boxes" in line
    assert line.endswith("Lower it, e.g. --set tracker.min_confidence=0.5")
    # 18 of 20 below: 90 % -> no warning (and tracks exist)
    assert _warn(_tracker("deepsort", min_confidence=0.8), [0.5] * 18 + [0.9] * 2,
                 n_tracks=3) == []


def test_a_height_gate_warns_in_pixels():
    (line,) = _warn(_tracker("strongsort", min_detection_height=50.0), [0.9] * 10,
                    heights=[20.0] * 5 + [30.0] * 5, n_tracks=0)
    assert "tracker.min_detection_height 50 px (to be kept) is above all of the 10 " \
           "detection heights (median 25 px, range 20–30 px)" in line
    assert line.endswith("--set tracker.min_detection_height=20")


def test_no_track_at_all_warns_once_enough_frames_had_detections():
    scores = [0.9] * 12
    (line,) = _warn(_tracker("python:my_trk.py:make"), scores, frames=range(1, 13))
    assert line == ("tracker my_trk.py:make output no track although 12 frames had "
                    "detections, 12 detection scores (median 0.90, range 0.90–0.90): check "
                    "its tracker.* settings against the detector's scores and boxes")
    # 9 frames (three detections each): too short to tell
    assert _warn(_tracker("deepsort"), [0.9] * 27, frames=np.repeat(np.arange(9), 3)) == []
    assert _warn(_tracker("deepsort"), [0.9] * 12, n_tracks=1) == []


@pytest.mark.parametrize("kind", ["none", "deepsort"])
def test_nothing_to_say_without_detections_or_tracker(kind):
    assert _warn(_tracker(kind), []) == []
    if kind == "none":
        assert _warn(_tracker(kind), [0.1] * 50) == []
