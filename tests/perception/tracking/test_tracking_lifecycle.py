"""Track lifecycle: tentative, confirmed, deleted; ID numbering."""

from __future__ import annotations

import numpy as np
from tracking_helpers import box, frame, unit

from perception.tracking import Tracker, TrackerConfig, TrackState

EMPTY = (np.zeros((0, 4)), np.zeros(0), np.zeros(0, int), np.zeros((0, 8), np.float32))


def test_confirmed_after_n_init_hits() -> None:
    tr = Tracker(TrackerConfig(min_confidence=0.0, n_init=3))
    outs = [tr.update(*frame([box(100 + k, 200)], [unit(0)])) for k in range(4)]
    assert [len(o) for o in outs] == [0, 0, 1, 1]
    assert tr.tracks[0].state == TrackState.CONFIRMED
    assert outs[2][0].state == "confirmed" and outs[2][0].age == 3


def test_tentative_deleted_on_first_miss() -> None:
    tr = Tracker(TrackerConfig(min_confidence=0.0))
    tr.update(*frame([box(100, 200)], [unit(0)]))
    tr.update(*frame([box(101, 200)], [unit(0)]))
    assert len(tr.tracks) == 1 and tr.tracks[0].state == TrackState.TENTATIVE
    tr.update(*EMPTY)
    assert tr.tracks == []


def test_confirmed_deleted_after_more_than_max_age_misses() -> None:
    tr = Tracker(TrackerConfig(min_confidence=0.0, max_age=3))
    for k in range(3):
        tr.update(*frame([box(100 + k, 200)], [unit(0)]))
    out = tr.update(*EMPTY)
    assert [o.time_since_update for o in out] == [1]  # missed only this frame: output
    for misses in (2, 3):
        assert tr.update(*EMPTY) == []
        assert len(tr.tracks) == 1, f"deleted after {misses} misses"
    tr.update(*EMPTY)  # the 4th miss: more than max_age
    assert tr.tracks == []


def test_ids_from_one_and_tentatives_use_them_up() -> None:
    tr = Tracker(TrackerConfig(min_confidence=0.0))
    # Distinct scores: detections are taken in falling score order (the reference app's NMS).
    tr.update(*frame([box(100, 200), box(400, 200)], [unit(0), unit(1)], [0.95, 0.9]))
    # The second box never comes back: its tentative track 2 dies, its ID stays used.
    for k in range(1, 4):
        out = tr.update(*frame([box(100 + k, 200)], [unit(0)]))
    assert [o.track_id for o in out] == [1]
    out = None
    for k in range(4):
        out = tr.update(*frame([box(101 + k, 200), box(700, 300)], [unit(0), unit(2)], [0.95, 0.9]))
    assert [o.track_id for o in out] == [1, 3]


def test_class_is_the_majority_of_the_detections() -> None:
    tr = Tracker(TrackerConfig(min_confidence=0.0))
    classes = [1, 0, 1, 1, 0]
    for k, c in enumerate(classes):
        b, s, _, f = frame([box(100 + k, 200)], [unit(0)])
        out = tr.update(b, s, np.array([c]), f)
    assert out[0].class_id == 1
    x1, y1, x2, y2 = out[0].box
    assert out[0].centre == ((x1 + x2) / 2, (y1 + y2) / 2) or np.allclose(
        out[0].centre, ((x1 + x2) / 2, (y1 + y2) / 2)
    )
