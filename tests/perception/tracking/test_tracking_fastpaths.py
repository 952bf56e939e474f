"""The small-input shortcuts agree with the plain computations they stand for."""

from __future__ import annotations

import numpy as np
from tracking_slow_reference import assign

from perception.tracking.linear_assignment import matching_cascade, min_cost_matching
from perception.tracking.nn_matching import GalleryMetric, normalize_rows
from perception.tracking.preprocessing import non_max_suppression, preprocess


def test_min_cost_matching_equals_reference_rule_on_random_shapes() -> None:
    rng = np.random.default_rng(0)
    for _ in range(300):
        t, n = rng.integers(1, 6, 2)
        cost = rng.choice([0.05, 0.1, 0.3, 1e5], (t, n)) + rng.uniform(0, 0.1, (t, n))
        if rng.random() < 0.3:
            cost = np.round(cost, 1)  # ties
        rows, cols = list(range(10, 10 + t)), list(range(20, 20 + n))
        ours = min_cost_matching(cost.copy(), 0.2, rows, cols)
        assert ours == assign(cost.copy(), 0.2, rows, cols)


def test_single_level_cascade_equals_level_loop() -> None:
    rng = np.random.default_rng(1)
    for _ in range(100):
        t, n = rng.integers(1, 6, 2)
        cost = rng.uniform(0, 0.4, (t, n))
        fast = matching_cascade(cost.copy(), 0.2, 30, list(range(t)), [1] * t, range(n))
        # The same tracks at one deeper level take the general level-by-level path.
        slow = matching_cascade(
            np.vstack([cost, np.zeros((1, n))]),
            0.2,
            30,
            list(range(t + 1)),
            [1] * t + [31],
            range(n),
        )
        assert fast[0] == slow[0] and fast[2] == slow[2]
        assert sorted(fast[1]) == sorted(k for k in slow[1] if k < t)


def test_masked_distance_matches_full_distance() -> None:
    rng = np.random.default_rng(2)
    metric = GalleryMetric(0.2, budget=4)
    ids = [3, 5, 8]
    for _ in range(6):
        metric.partial_fit(list(normalize_rows(rng.normal(size=(3, 16)))), ids, ids)
    feats = normalize_rows(rng.normal(size=(4, 16)))
    full = metric.distance(feats, ids)
    for mask in (np.eye(3, 4, dtype=bool), rng.random((3, 4)) < 0.5, np.zeros((3, 4), bool)):
        got = metric.distance(feats, ids, mask, fill=1e5)
        assert got.dtype == np.float64
        np.testing.assert_allclose(got[mask], full[mask], rtol=0, atol=1e-6)
        assert (got[~mask] == 1e5).all()


def test_preprocess_shortcut_equals_filter_then_nms() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        tlwh = np.c_[rng.uniform(0, 100, (6, 2)), rng.uniform(-1, 30, (6, 2))]
        scores = rng.uniform(0, 1, 6)
        for min_conf, overlap, min_h in ((0.0, 1.0, 0.0), (0.3, 1.0, 0.0), (0.0, 0.5, 5.0)):
            keep = np.flatnonzero(~(tlwh[:, 3] < min_h) & (scores >= min_conf))
            plain = keep[non_max_suppression(tlwh[keep], overlap, scores[keep])]
            got = preprocess(tlwh, scores, min_conf, overlap, min_h)
            np.testing.assert_array_equal(got, plain)
