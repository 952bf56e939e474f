"""Detection scores per box-height band, on a hand-made case."""

from __future__ import annotations

import numpy as np
import pytest

from perception.metrics.detection import match_detections, per_height


def test_per_height_bands_take_their_gt_matches_and_their_own_false_positives() -> None:
    # frame 1: a 20 px GT (small) found exactly; a 100 px GT (large) found at IoU 0.8;
    # one unmatched 30 px false positive (middle band)
    gt_f = np.array([1, 1])
    gt_b = np.array([[0, 0, 10, 20], [100, 100, 50, 100]], float)
    det_f = np.array([1, 1, 1])
    det_b = np.array([[0, 0, 10, 20], [100, 100, 50, 80], [300, 300, 20, 30]], float)
    det_s = np.array([0.9, 0.8, 0.7])
    m = match_detections(gt_f, gt_b, det_f, det_b, det_s)
    bands = per_height(m, gt_b[:, 3], det_b[:, 3])
    assert bands["<24"]["n_gt"] == 1 and bands["<24"]["AP50"] == pytest.approx(1.0)
    assert bands[">=64"]["mIoU_matched"] == pytest.approx(0.8)
    assert bands[">=64"]["n_det"] == 1  # its own match only (the 80 px detection)
    mid = bands["24-64"]
    assert mid["n_gt"] == 0 and mid["n_det"] == 1 and mid["FP"] == 1 and mid["AP50"] == 0.0
