"""NMS against a brute-force reference; k-means recovers planted clusters."""

from __future__ import annotations

import numpy as np

from perception.boxes import iou_xyxy
from perception.detector.anchors import kmeans_anchors, split_by_scale, wh_iou
from perception.detector.nms import batched_nms


def _brute_nms(boxes, scores, classes, thr):
    keep = []
    for i in sorted(range(len(boxes)), key=lambda i: -scores[i]):
        if all(classes[k] != classes[i] or iou_xyxy(boxes[i:i + 1], boxes[k:k + 1])[0, 0] <= thr
               for k in keep):
            keep.append(i)
    return keep


def test_nms_matches_brute_force() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        n = int(rng.integers(1, 60))
        xy = rng.uniform(0, 100, (n, 2))
        wh = rng.uniform(5, 40, (n, 2))
        boxes = np.concatenate([xy, xy + wh], 1)
        scores = rng.uniform(0, 1, n)
        classes = rng.integers(0, 2, n)
        got = batched_nms(boxes, scores, classes, 0.45).tolist()
        assert got == _brute_nms(boxes, scores, classes, 0.45)


def test_nms_is_class_aware_and_handles_empty() -> None:
    boxes = np.array([[0, 0, 10, 10], [0, 0, 10, 10]], float)
    assert sorted(batched_nms(boxes, np.array([0.9, 0.8]), np.array([0, 1]), 0.5)) == [0, 1]
    assert batched_nms(boxes, np.array([0.9, 0.8]), np.array([1, 1]), 0.5).tolist() == [0]
    assert len(batched_nms(np.zeros((0, 4)), np.zeros(0), np.zeros(0), 0.5)) == 0


def test_kmeans_recovers_planted_clusters() -> None:
    rng = np.random.default_rng(0)
    planted = np.array([[20, 30], [60, 50], [90, 120], [160, 180], [200, 90], [330, 170]], float)
    wh = np.concatenate([c * rng.normal(1.0, 0.04, (200, 2)) for c in planted])
    centres, mean_iou = kmeans_anchors(wh, k=6, seed=1)
    assert mean_iou > 0.85
    assert np.all(np.diff(centres.prod(1)) > 0)  # sorted by area
    assert np.all(wh_iou(planted, centres).max(1) > 0.9)
    by_scale = split_by_scale(centres, 2)
    assert by_scale.shape == (2, 3, 2)
    assert by_scale[0].prod(1).min() > by_scale[1].prod(1).max()  # largest three → 13×13


def test_kmeans_is_seeded() -> None:
    wh = np.random.default_rng(5).uniform(10, 300, (300, 2))
    a, _ = kmeans_anchors(wh, 6, seed=2)
    b, _ = kmeans_anchors(wh, 6, seed=2)
    assert np.array_equal(a, b)


def test_merge_clusters_is_the_score_squared_mean_of_overlapping_same_class_boxes():
    from perception.detector.nms import merge_clusters

    boxes = np.array([[0, 0, 10, 10], [1, 1, 11, 11], [0, 0, 10, 12], [50, 50, 60, 60],
                      [0, 0, 10, 10]], dtype=float)
    scores = np.array([0.8, 0.4, 0.4, 0.9, 0.7])
    classes = np.array([0, 0, 0, 0, 1])  # the last box is another class: never merged
    merged = merge_clusters(boxes, scores, classes, np.array([3, 0, 4]), merge_iou=0.6)
    # box 1 overlaps box 0 by 81/119 = 0.68 > 0.6, box 2 by 100/120 = 0.83: both join
    w = np.array([0.64, 0.16, 0.16])
    expected = (w[:, None] * boxes[:3]).sum(0) / w.sum()
    np.testing.assert_allclose(merged[1], expected)
    np.testing.assert_allclose(merged[1], [1 / 6, 1 / 6, 10 + 1 / 6, 10 + 1 / 2])
    np.testing.assert_allclose(merged[0], boxes[3])  # alone: unchanged
    np.testing.assert_allclose(merged[2], boxes[4])
    # above the threshold nothing joins: plain NMS boxes
    np.testing.assert_allclose(merge_clusters(boxes, scores, classes, np.array([0]), 0.9)[0],
                               boxes[0])
