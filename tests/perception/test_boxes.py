"""The one IoU and the one matcher: hand-computed cases, the degenerate-box rule, callers."""

from __future__ import annotations

import numpy as np
import pytest

from perception.boxes import iou_from_corners, iou_xywh, iou_xyxy
from perception.detector.nms import batched_nms, merge_clusters
from perception.errors import InputError
from perception.metrics.matching import match_boxes, match_map
from perception.tracking.iou_matching import iou_matrix as deep_sort_iou

UNIT = [0.0, 0.0, 1.0, 1.0]


@pytest.mark.parametrize(("a", "b", "want"), [
    (UNIT, UNIT, 1.0),
    (UNIT, [0.5, 0.0, 1.5, 1.0], 0.5 / 1.5),            # half overlap: 0.5 / (1 + 1 - 0.5)
    (UNIT, [0.5, 0.5, 1.5, 1.5], 0.25 / 1.75),          # quarter overlap
    ([0, 0, 2, 2], [0.5, 0.5, 1.5, 1.5], 1.0 / 4.0),    # nested: inner area / outer area
    (UNIT, [1.0, 0.0, 2.0, 1.0], 0.0),                  # touching edges
    (UNIT, [3.0, 3.0, 4.0, 4.0], 0.0),                  # apart
    ([0, 0, 0, 1], [0, 0, 0, 1], 0.0),                  # zero width, identical: still 0
    ([0, 0, 1, 0], UNIT, 0.0),                          # zero height inside a box
    ([2, 2, 2, 2], [2, 2, 2, 2], 0.0),                  # a point with itself
    ([1, 1, 0, 0], [1, 1, 0, 0], 0.0),                  # inverted both ways (positive area)
    ([1, 0, 0, 1], UNIT, 0.0),                          # inverted in x (negative area)
    ([0, 0, 1e-9, 1e-9], [0, 0, 1e-9, 1e-9], 0.0),      # area 1e-18 px² ≤ eps: empty
])
def test_hand_computed_and_degenerate(a: list, b: list, want: float) -> None:
    got = iou_xyxy(np.array([a], float), np.array([b], float))
    assert got.shape == (1, 1)
    assert got[0, 0] == pytest.approx(want, abs=1e-15)
    assert not np.signbit(got).any() and np.isfinite(got).all()
    # symmetric
    assert iou_xyxy(np.array([b], float), np.array([a], float))[0, 0] == got[0, 0]


def test_xywh_equals_xyxy_and_shapes() -> None:
    rng = np.random.default_rng(0)
    xywh = np.c_[rng.uniform(0, 100, (7, 2)), rng.uniform(0, 30, (7, 2))]
    xyxy = np.c_[xywh[:, :2], xywh[:, :2] + xywh[:, 2:]]
    np.testing.assert_array_equal(iou_xywh(xywh, xywh[:3]), iou_xyxy(xyxy, xyxy[:3]))
    assert iou_xyxy(np.zeros((0, 4)), xyxy).shape == (0, 7)
    assert iou_xyxy(xyxy, np.zeros((0, 4))).shape == (7, 0)
    diag = np.diag(iou_xyxy(xyxy, xyxy))
    np.testing.assert_allclose(diag[(xywh[:, 2] > 0) & (xywh[:, 3] > 0)], 1.0)


def test_matches_trackeval_to_the_bit() -> None:
    dataset = pytest.importorskip("trackeval.datasets._base_dataset")
    rng = np.random.default_rng(1)
    a = np.c_[rng.uniform(0, 50, (20, 2)), rng.uniform(0, 20, (20, 2))]
    b = np.c_[rng.uniform(0, 50, (15, 2)), rng.uniform(0, 20, (15, 2))]
    a[:3, 2] = 0.0  # zero width
    want = dataset._BaseDataset._calculate_box_ious(a.copy(), b.copy(), box_format="xywh")
    np.testing.assert_array_equal(iou_xywh(a, b), want)


def test_deep_sort_keeps_its_float32_arithmetic_and_the_rule() -> None:
    tracks = np.array([[10.0, 10.0, 20.0, 40.0], [5.0, 5.0, 0.0, 0.0]])
    dets = np.array([[12.3, 11.7, 19.1, 41.2], [5.0, 5.0, 0.0, 0.0]], np.float32)
    got = deep_sort_iou(tracks, dets)
    # the reference's own formula on the non-degenerate pair
    br = np.minimum(tracks[0, :2] + tracks[0, 2:], dets[0, :2] + dets[0, 2:])
    tl = np.maximum(tracks[0, :2], dets[0, :2])
    inter = np.maximum(0.0, br - tl).prod()
    ref = inter / (tracks[0, 2:].prod() + dets[0, 2:].prod() - inter)
    assert got[0, 0] == ref
    assert got[1, 1] == 0.0 and np.isfinite(got).all()  # the reference gives NaN (0 / 0)


def test_corners_function_keeps_dtypes() -> None:
    a = np.array([[0, 0, 2, 2]], np.float32)
    got = iou_from_corners(a[:, :2], a[:, 2:], a[:, :2], a[:, 2:],
                           np.array([4.0], np.float32), np.array([4.0], np.float32))
    assert got.dtype == np.float32 and got[0, 0] == 1.0


def test_nms_ignores_degenerate_boxes() -> None:
    boxes = np.array([[0, 0, 10, 10], [0, 0, 10, 10], [5, 5, 5, 5], [5, 5, 5, 5]], float)
    scores = np.array([0.9, 0.8, 0.7, 0.6])
    keep = batched_nms(boxes, scores, np.zeros(4, int), 0.5).tolist()
    assert keep == [0, 2, 3]  # the duplicate goes; the two points suppress nothing
    merged = merge_clusters(boxes, scores, np.zeros(4, int), np.array(keep), 0.6)
    np.testing.assert_array_equal(merged[1:], boxes[2:])  # a degenerate box keeps itself


# ------------------------------------------------------------------ the one matcher
CROSS = np.array([[0.9, 0.6],
                  [0.7, 0.0]])  # greedy takes 0.9 then nothing; Hungarian 0.6 + 0.7


@pytest.mark.parametrize(("kwargs", "want"), [
    (dict(min_iou=0.5, method="greedy"), {0: 0}),
    (dict(min_iou=0.5, method="hungarian", gate="before"), {0: 1, 1: 0}),
    (dict(min_iou=0.5, method="hungarian", gate="after"), {0: 1, 1: 0}),
    (dict(min_iou=0.65, method="hungarian", gate="before"), {0: 0}),   # 0.6 gated out first
    (dict(min_iou=0.65, method="hungarian", gate="after"), {1: 0}),    # 0.6 assigned, dropped
    (dict(min_iou=None, method="hungarian"), {0: 1, 1: 0}),
    (dict(min_iou=0.95, method="greedy"), {}),
])
def test_matcher_methods(kwargs: dict, want: dict) -> None:
    assert match_map(CROSS, **kwargs) == want


def test_matcher_never_pairs_boxes_that_do_not_overlap() -> None:
    zero = np.zeros((2, 3))
    for method in ("greedy", "hungarian"):
        for gate in ("before", "after"):
            rows, _ = match_boxes(zero, 0.0, method, gate)
            assert len(rows) == 0
    rows, cols = match_boxes(zero, None)  # None keeps the whole assignment
    assert len(rows) == 2
    assert match_boxes(np.zeros((0, 3)), 0.5)[0].dtype == np.int64


def test_matcher_threshold_is_inclusive_and_bad_options_are_input_errors() -> None:
    assert match_map(np.array([[0.5]]), 0.5, method="greedy") == {0: 0}
    assert match_map(np.array([[0.5]]), 0.5, gate="after") == {0: 0}
    with pytest.raises(InputError, match="method"):
        match_boxes(CROSS, 0.5, method="best")
    with pytest.raises(InputError, match="gate"):
        match_boxes(CROSS, 0.5, gate="during")
