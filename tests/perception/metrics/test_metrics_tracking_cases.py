"""Tracking metrics on hand-built sequences whose answers are worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from perception.metrics import score_arrays

BOX = [0.0, 0.0, 10.0, 20.0]


def gt_row(frame, oid, box=BOX, active=1, cls=1, vis=1.0):
    return [frame, oid, *box, active, cls, vis]


def tr_row(frame, tid, box=BOX, cls=-1):
    return [frame, tid, *box, 1, cls, -1, -1]


def track(gt, tr, **kw):
    return score_arrays(np.array(gt, float), np.array(tr, float).reshape(-1, 10), **kw)["tracking"]


def test_known_id_switch():
    gt = [gt_row(f, 1) for f in range(1, 5)]
    tr = [tr_row(f, 7 if f <= 2 else 8) for f in range(1, 5)]
    r = track(gt, tr)
    assert (r["CLR_TP"], r["FP"], r["FN"], r["IDSW"], r["Frag"], r["MT"]) == (4, 0, 0, 1, 0, 1)
    assert r["MOTA"] == pytest.approx(0.75)  # (4 - 0 - 1) / 4
    assert r["MOTP"] == pytest.approx(1.0)
    assert r["IDF1"] == pytest.approx(0.5)  # IDTP 2, IDFP 2, IDFN 2
    assert r["DetA"] == pytest.approx(1.0)
    assert r["AssA"] == pytest.approx(0.5)  # each pair: 2 / (4 + 2 - 2)
    assert r["HOTA"] == pytest.approx(math.sqrt(0.5))


def test_known_miss_and_fragmentation():
    stray = [300.0, 300.0, 10.0, 10.0]
    gt = [gt_row(f, 1) for f in range(1, 5)]
    tr = [tr_row(f, 5) for f in (1, 2, 4)] + [tr_row(3, 9, stray)]
    r = track(gt, tr)
    assert (r["CLR_TP"], r["FP"], r["FN"], r["IDSW"], r["Frag"]) == (3, 1, 1, 0, 1)
    assert (r["MT"], r["PT"], r["ML"]) == (0, 1, 0)  # tracked 3/4 = 0.75 is not > 0.8
    assert r["MOTA"] == pytest.approx(0.5)  # (3 - 1 - 0) / 4
    assert r["IDF1"] == pytest.approx(0.75)  # IDTP 3, IDFN 1, IDFP 1
    assert r["DetA"] == pytest.approx(0.6)  # 3 / (3 + 1 + 1)
    assert r["AssA"] == pytest.approx(0.75)  # 3 / (4 + 3 - 3)
    assert r["HOTA"] == pytest.approx(math.sqrt(0.45))


def test_miss_in_a_frame_without_any_track_box_is_no_fragmentation():
    """TrackEval's CLEAR skips a frame with no tracker box before it updates the
    'tracked in the previous frame' state, so this gap fragments nothing; we do the same."""
    gt = [gt_row(f, 1) for f in range(1, 5)]
    r = track(gt, [tr_row(f, 5) for f in (1, 2, 4)])
    assert (r["CLR_TP"], r["FN"], r["Frag"], r["MOTA"]) == (3, 1, 0, 0.75)


FAR = [100.0, 0.0, 10.0, 20.0]


@pytest.mark.parametrize("reason", [dict(vis=0.1), dict(active=0), dict(box=[100, 0, 10, 8])])
def test_dont_care_box_is_neither_hit_nor_miss(reason):
    box = reason.pop("box", FAR)
    gt = [gt_row(1, 1), gt_row(1, 2, box=box, **reason)]
    # missed: no FN when don't-care, one FN when everything counts
    assert track(gt, [tr_row(1, 5)])["FN"] == 0
    assert track(gt, [tr_row(1, 5)], min_visibility=0, min_height=0)["FN"] == (
        0 if reason.get("active") == 0 else 1)
    # covered: the covering track is removed, so no FP either
    r = track(gt, [tr_row(1, 5), tr_row(1, 6, box=box)])
    assert (r["CLR_TP"], r["FP"], r["FN"], r["MOTA"]) == (1, 0, 0, 1.0)
    assert r["num_tracker_dets"] == 1


def test_track_barely_touching_dont_care_box_stays_a_false_positive():
    gt = [gt_row(1, 1), gt_row(1, 2, box=FAR, vis=0.1)]
    shifted = [FAR[0] + 6.0, 0.0, 10.0, 20.0]  # IoU 4/16 = 0.25 < 0.5: not a match
    r = track(gt, [tr_row(1, 5), tr_row(1, 6, box=shifted)])
    assert (r["CLR_TP"], r["FP"], r["FN"]) == (1, 1, 0)


def test_per_class_by_gt_overlap_and_by_track_class():
    gt = [gt_row(f, 1, cls=1) for f in (1, 2)] + [gt_row(f, 2, FAR, cls=2) for f in (1, 2)]
    stray = [300.0, 300.0, 10.0, 10.0]
    tr = ([tr_row(f, 5) for f in (1, 2)] + [tr_row(f, 6, FAR) for f in (1, 2)]
          + [tr_row(1, 9, stray)])
    r = track(gt, tr)
    assert r["per_class_source"] == "gt overlap"
    person, buffalo = r["per_class"]["person"], r["per_class"]["water_buffalo"]
    assert (person["CLR_TP"], person["FP"], person["FN"]) == (2, 1, 0)  # stray FP in both
    assert (buffalo["CLR_TP"], buffalo["FP"], buffalo["FN"]) == (2, 1, 0)
    assert (r["CLR_TP"], r["FP"]) == (4, 1)

    labelled = [row[:7] + [2] + row[8:] for row in tr]  # every track claims water_buffalo
    r = track(gt, labelled)
    assert r["per_class_source"] == "hypothesis class"
    assert r["per_class"]["person"]["CLR_TP"] == 0
    assert r["per_class"]["person"]["FN"] == 2
    assert r["per_class"]["water_buffalo"]["FP"] == 3


def test_no_tracks_and_no_gt():
    gt = [gt_row(f, 1) for f in range(1, 4)]
    r = track(gt, [])
    assert (r["FN"], r["FP"], r["MOTA"], r["HOTA"], r["IDF1"], r["ML"]) == (3, 0, 0, 0, 0, 1)
    r = score_arrays(np.zeros((0, 9)), np.array([tr_row(1, 1)]))["tracking"]
    assert (r["FP"], r["MOTA"]) == (1, 0.0)


def test_300_frames_with_12_objects_score_consistently(synth):
    # a long, crowded sequence (timing is not asserted here: a loaded machine's wall clock
    # says nothing; the counts must add up)
    gt, tracks = synth(11, num_frames=300, max_objects=12)
    dets = tracks.copy()
    dets[:, 1] = -1
    r = score_arrays(gt, tracks, dets)["tracking"]
    assert r["CLR_TP"] + r["FN"] == len(gt)
    assert r["CLR_TP"] + r["FP"] == len(tracks)
    assert r["IDTP"] + r["IDFN"] == len(gt)
    assert 0.0 <= r["HOTA"] <= 1.0 and 0.0 <= r["IDF1"] <= 1.0
