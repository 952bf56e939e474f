"""Assignment rules: threshold handling, the gate, and the cascade's priority."""

from __future__ import annotations

import numpy as np
from tracking_helpers import box, frame, unit

from perception.tracking import Tracker, TrackerConfig
from perception.tracking.linear_assignment import matching_cascade, min_cost_matching


def test_costs_above_threshold_are_clamped_and_rejected() -> None:
    cost = np.array([[0.1, 0.5], [0.6, 0.9]])
    matches, ut, ud = min_cost_matching(cost, 0.3, [10, 11], [20, 21])
    assert matches == [(10, 20)]
    assert ut == [11] and ud == [21]
    assert cost[1, 1] == 0.3 + 1e-5  # the reference's clamp


def test_cascade_prefers_the_recently_seen_track() -> None:
    # Track 0 was missed 3 frames, track 1 only the last: though track 0 fits better,
    # the cascade offers the detection to track 1 first.
    cost = np.array([[0.01], [0.15]])
    matches, unmatched_tracks, unmatched_dets = matching_cascade(cost, 0.2, 30, [0, 1], [3, 1], [0])
    assert matches == [(1, 0)] and unmatched_tracks == [0] and unmatched_dets == []
    matches, _, _ = matching_cascade(np.array([[0.01], [0.15]]), 0.2, 30, [0, 1], [1, 3], [0])
    assert matches == [(0, 0)]


def test_gate_rejects_a_far_detection() -> None:
    tr = Tracker(TrackerConfig(min_confidence=0.0))
    f = unit(0)
    for k in range(5):
        out = tr.update(*frame([box(100 + 2 * k, 200)], [f]))
    assert [o.track_id for o in out] == [1]
    # Same appearance, 300 px away: outside the Mahalanobis gate, so a new track starts
    # and track 1 is missed.
    out = tr.update(*frame([box(400, 200)], [f]))
    assert [o.track_id for o in out] == [1] and out[0].time_since_update == 1
    assert [t.track_id for t in tr.tracks] == [1, 2]
    # A detection near the prediction is matched again.
    out = tr.update(*frame([box(112, 200)], [f]))
    assert out[0].track_id == 1 and out[0].time_since_update == 0


def test_appearance_gate_rejects_a_different_descriptor() -> None:
    tr = Tracker(TrackerConfig(min_confidence=0.0))
    for k in range(4):
        tr.update(*frame([box(100 + k, 200)], [unit(0)]))
    tr.config.max_iou_distance = 0.0  # no IoU fallback for the confirmed track
    out = tr.update(*frame([box(104, 200)], [unit(1)]))  # same place, other look
    assert [o.time_since_update for o in out] == [1]


def test_lambda_weighting_combines_costs() -> None:
    cfg = TrackerConfig(min_confidence=0.0, lambda_motion=0.5)
    tr = Tracker(cfg)
    for k in range(5):
        out = tr.update(*frame([box(100 + 2 * k, 200)], [unit(0)]))
    assert [o.track_id for o in out] == [1] and out[0].time_since_update == 0
