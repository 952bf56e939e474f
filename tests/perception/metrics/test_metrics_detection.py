"""Detection scores on tiny cases computed by hand."""

from __future__ import annotations

import numpy as np
import pytest

from perception.metrics import average_precision, match_detections, score_arrays, summarise

A = [0.0, 0.0, 10.0, 10.0]
B = [100.0, 0.0, 10.0, 10.0]
B_SHIFTED = [105.0, 0.0, 10.0, 10.0]  # IoU with B: 50 / 150 = 1/3


def gt_rows(*rows):
    return np.array([[f, i, *box, 1, cls, 1.0] for f, i, box, cls in rows], float)


def det_rows(*rows, cls=-1):
    return np.array([[f, -1, *box, s, cls, -1, -1] for f, box, s in rows], float).reshape(-1, 10)


def detect(gt, dets, **kw):
    tracks = np.zeros((0, 10))
    return score_arrays(gt, tracks, dets, min_height=0, **kw)["detection"]


def test_strict_vs_matched_miou_precision_recall_ap():
    gt = gt_rows((1, 1, A, 1), (1, 2, B, 1))
    d = detect(gt, det_rows((1, A, 0.9), (1, B_SHIFTED, 0.8)))
    assert d["mIoU"] == pytest.approx((1 + 1 / 3) / 2)  # strict: the 1/3 pair counts
    assert d["mIoU_matched"] == pytest.approx(1.0)  # only pairs with IoU >= 0.5
    assert (d["precision"], d["recall"], d["TP"], d["FP"], d["FN"]) == (0.5, 0.5, 1, 1, 1)
    assert d["AP50"] == pytest.approx(0.5)  # TP then FP: recall 0.5 at precision 1


def test_unmatched_gt_scores_zero_in_strict_miou():
    gt = gt_rows((1, 1, A, 1), (2, 2, B, 1))
    d = detect(gt, det_rows((1, A, 0.9)))
    assert d["mIoU"] == pytest.approx(0.5)
    assert d["mIoU_matched"] == pytest.approx(1.0)


def test_average_precision_by_hand():
    """Two GT; ranked TP, FP, TP: recall .5 @ precision 1, recall 1 @ precision 2/3."""
    assert average_precision(np.array([0.9, 0.8, 0.7]), np.array([1, 0, 1], bool), 2) == (
        pytest.approx(0.5 * 1 + 0.5 * 2 / 3))
    # the same from boxes: a duplicate of A is an FP under VOC matching (A already taken)
    gt = gt_rows((1, 1, A, 1), (1, 2, B, 1))
    d = detect(gt, det_rows((1, A, 0.9), (1, A, 0.8), (1, B, 0.7)))
    assert d["AP50"] == pytest.approx(5 / 6)
    assert average_precision(np.array([]), np.array([], bool), 3) == 0.0
    assert average_precision(np.array([0.5]), np.array([True]), 0) == 0.0


def test_ranking_uses_scores_not_file_order():
    m = match_detections([1, 1], [A, B], [1, 1], [A, [300, 300, 5, 5]], [0.1, 0.9])
    assert summarise(m)["AP50"] == pytest.approx(0.5 * 0.5)  # FP first, then TP at 1/2


def test_per_class_and_per_distance():
    gt = gt_rows((1, 1, A, 1), (1, 2, B, 2))
    dets = det_rows((1, A, 0.9), (1, B_SHIFTED, 0.8))
    d = detect(gt, dets, distances=np.array([5.0, 15.0]))
    assert d["per_class_source"] == "gt overlap"
    person, buffalo = d["per_class"]["person"], d["per_class"]["water_buffalo"]
    assert (person["mIoU"], person["recall"], person["precision"], person["AP50"]) == (1, 1, 1, 1)
    assert buffalo["mIoU"] == pytest.approx(1 / 3)
    assert (buffalo["recall"], buffalo["precision"]) == (0, 0)
    near, mid, far = (d["per_distance"][k] for k in ("0-10", "10-20", "20-40"))
    assert (near["mIoU"], near["recall"], near["n_gt"]) == (1, 1, 1)
    assert (mid["mIoU"] == pytest.approx(1 / 3), mid["recall"], mid["n_gt"]) == (True, 0, 1)
    assert far["n_gt"] == 0

    # detections that carry a class are matched only within it
    d = detect(gt, det_rows((1, A, 0.9), (1, B, 0.8), cls=2))
    assert d["per_class_source"] == "hypothesis class"
    assert d["per_class"]["person"]["recall"] == 0
    assert d["per_class"]["water_buffalo"]["FP"] == 1
    assert d["recall"] == 1.0  # overall matching ignores class


def test_detection_on_dont_care_box_is_removed():
    gt = np.array([[1, 1, *A, 1, 1, 1.0], [1, 2, *B, 1, 1, 0.1]])
    d = detect(gt, det_rows((1, A, 0.9), (1, B, 0.8)))
    assert (d["n_gt"], d["n_det"], d["precision"], d["recall"], d["AP50"]) == (1, 1, 1, 1, 1)


def test_distances_must_match_gt_rows():
    from perception.errors import InputError

    with pytest.raises(InputError, match="distances"):
        detect(gt_rows((1, 1, A, 1)), det_rows((1, A, 0.9)), distances=np.array([1.0, 2.0]))
