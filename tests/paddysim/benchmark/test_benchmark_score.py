"""Scoring and the --baseline rule on hand-made rows and JSON."""

from __future__ import annotations

import numpy as np
import pytest

from paddysim.hazard import benchmark_score as scoring
from paddysim.hazard.benchmark_episode import match_rows


def _row(kind="hazard", **kw):
    base = {"status": "ok", "kind": kind, "seed": 0, "collision": False, "contact": False,
            "contact_while_stopped": False, "contact_while_driving_away": False,
            "near_miss": False, "reached_goal": True, "time_s": 30.0, "free_time_s": 30.0,
            "time_lost_s": 0.0, "stop_time_s": 0.0, "stopped": False, "detected": True,
            "first_detection_range_m": 10.0, "time_to_track_s": 0.2, "min_distance_m": 2.0}
    return {**base, **kw}


def test_case_summary_by_hand():
    rows = [_row(seed=0, collision=True, contact=True, first_detection_range_m=8.0,
                 min_distance_m=0.0, reached_goal=False, time_lost_s=None),
            _row(seed=1, first_detection_range_m=12.0, stop_time_s=3.0, time_lost_s=4.0),
            _row(seed=2, detected=False, first_detection_range_m=None, time_lost_s=2.0),
            {"status": "failed", "kind": "hazard", "seed": 3}]
    s = scoring.case_summary(rows, "hazard")
    assert s["episodes"] == 3 and s["failed"] == 1
    assert s["collision_rate"] == pytest.approx(1 / 3, abs=1e-4)
    assert s["finish_rate"] == pytest.approx(2 / 3, abs=1e-4)
    assert s["detected_rate"] == pytest.approx(2 / 3, abs=1e-4)
    assert s["first_detection_range_m"] == 10.0  # median of 8 and 12
    assert s["first_detection_range_min_m"] == 8.0
    assert s["min_distance_m"] == 0.0
    assert s["mean_min_distance_m"] == pytest.approx(4 / 3, abs=1e-3)
    assert s["stop_time_s"] == 1.0
    assert s["time_lost_s"] == 3.0  # the two that finished
    assert "needless_stop_rate" not in s


def test_overall_score_by_hand():
    rows = [_row(collision=True, contact=True, reached_goal=False),
            _row(), _row(), _row(contact=True, contact_while_stopped=True),
            _row("hazard_free", time_s=40.0, stopped=True),   # 30 / 40
            _row("hazard_free"),                               # 1
            _row("hazard_free", reached_goal=False, time_s=60.0)]  # 0
    o = scoring.overall(rows)
    assert o["safety"] == 0.75
    assert o["clean_pass"] == 0.5
    assert o["progress"] == 0.75
    assert o["efficiency"] == pytest.approx((0.75 + 1 + 0) / 3, abs=1e-4)
    assert o["score"] == pytest.approx(0.75 * 0.75 * 0.5833, abs=1e-3)
    assert o["needless_stop_rate"] == pytest.approx(1 / 3, abs=1e-4)
    assert o["collisions"] == 1 and o["contacts_while_stopped"] == 1


def test_always_stopping_scores_zero():
    rows = [_row(reached_goal=False, time_s=60.0) for _ in range(3)] + \
        [_row("hazard_free", reached_goal=False, time_s=60.0, stopped=True)]
    o = scoring.overall(rows)
    assert o["safety"] == 1.0 and o["score"] == 0.0 and o["needless_stop_rate"] == 1.0


def _bench(**cases):
    return {"cases": {k: {"collision_rate": c, "first_detection_range_m": r}
                      for k, (c, r) in cases.items()}}


def test_regression_rule():
    old = _bench(a=(0.0, 12.0), b=(0.2, 10.0), c=(0.0, 9.0), d=(0.0, None), gone=(0.0, 5.0))
    new = _bench(a=(0.2, 12.0),   # collisions rose
                 b=(0.2, 9.5),    # fell 0.5 m: within the 1 m tolerance
                 c=(0.0, 7.5),    # fell 1.5 m
                 d=(0.0, 3.0),    # never detected before: nothing to fall from
                 new_case=(1.0, None))  # not in the baseline: not compared
    found = scoring.regressions(new, old)
    assert len(found) == 2
    assert found[0].startswith("a: collision rate rose from 0.00 to 0.20")
    assert found[1].startswith("c: first-detection range fell from 9.0 m to 7.5 m")
    assert scoring.regressions(new, old, range_tolerance=2.0) == found[:1]
    assert scoring.regressions(old, old) == []
    lost = scoring.regressions(_bench(a=(0.0, None)), _bench(a=(0.0, 8.0)))
    assert lost == ["a: first detected at 8.0 m before, never now"]


def test_rows_match_the_nearest_actor_within_the_gate():
    actors = np.array([[11.8, 0.0], [21.8, 3.0]])  # 10 m and ~20.2 m from the front
    rows = np.zeros((3, 11))
    rows[0, [0, 3, 4]] = 1, 12.8, 1.3    # 1.64 m off actor 1: gate 1 + 1.0 = 2.0 → hit
    rows[1, [0, 3, 4]] = 1, 24.0, 3.0    # 2.2 m off actor 2: gate 1 + 2.02 → hit
    rows[2, [0, 3, 4]] = 0, 11.8, 0.0    # absent row: ignored
    assert match_rows(rows, actors) == {0, 1}
    rows[0, 3] = 14.0  # 2.55 m off: outside the gate
    assert match_rows(rows, actors) == {1}
    assert match_rows(rows, np.zeros((0, 2))) == set()


def test_recall_pools_actor_frames_and_groups_by_condition():
    rows = [_row(case="a", condition="noon", visible_frames=10, detected_frames=9),
            _row(case="a", condition="noon", visible_frames=30, detected_frames=15,
                 first_detection_range_m=6.0, collision=True),
            _row(case="b", condition="haze", visible_frames=20, detected_frames=5,
                 first_detection_range_m=4.0),
            _row(kind="hazard_free", case="c", condition="haze", visible_frames=0,
                 detected_frames=0, first_detection_range_m=None),
            {"status": "failed", "kind": "hazard", "case": "b", "condition": "haze"}]
    assert scoring.case_summary(rows[:2], "hazard")["recall"] == pytest.approx(24 / 40)
    assert scoring.case_summary(rows[3:4], "hazard_free")["recall"] is None
    groups = scoring.by_condition(rows)
    assert list(groups) == ["noon", "haze"]  # noon first, then by name
    assert groups["noon"] == {"cases": 1, "episodes": 2, "recall": 0.6,
                              "first_detection_range_m": 8.0, "collision_rate": 0.5}
    assert groups["haze"] == {"cases": 2, "episodes": 2, "recall": 0.25,
                              "first_detection_range_m": 4.0, "collision_rate": 0.0}
    # rows of a run without rendering (no counts): no recall, the rest still grouped
    assert scoring.by_condition([_row(condition="overcast")])["overcast"]["recall"] is None
