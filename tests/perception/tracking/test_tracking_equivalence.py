"""The optimised tracker against a slow, straightforward re-implementation of the
reference algorithm: same IDs on the same frames with the same boxes and classes."""

from __future__ import annotations

import numpy as np
import pytest
from tracking_slow_reference import SlowDeepSort

from perception.tracking import Tracker, TrackerConfig
from perception.tracking.synthetic import random_sequence

CASES = [
    dict(seed=0),
    dict(seed=1, nn_budget=3),
    dict(seed=2, min_confidence=0.3, nms_max_overlap=0.5),
    dict(seed=3, max_age=5, n_init=2, max_iou_distance=0.5, max_cosine_distance=0.3),
    dict(seed=4, min_confidence=0.0, min_detection_height=80, nn_budget=1),
]


def _run_both(case: dict) -> tuple[list, list]:
    case = dict(case)
    seed = case.pop("seed")
    cfg = TrackerConfig(**case)
    slow = SlowDeepSort(
        max_cosine_distance=cfg.max_cosine_distance,
        nn_budget=cfg.nn_budget,
        max_age=cfg.max_age,
        n_init=cfg.n_init,
        max_iou_distance=cfg.max_iou_distance,
        min_confidence=cfg.min_confidence,
        nms_max_overlap=cfg.nms_max_overlap,
        min_height=cfg.min_detection_height,
    )
    fast = Tracker(cfg)
    ours, theirs = [], []
    for rows in random_sequence(seed=seed, frames=150, targets=10, feature_noise=0.5):
        out = fast.update_tlwh(rows[:, :4], rows[:, 4], rows[:, 5].astype(int), rows[:, 6:])
        ours.append([(o.track_id, np.array(o.tlwh), o.class_id) for o in out])
        theirs.append(slow.frame(rows))
    return ours, theirs


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"seed{c['seed']}")
def test_same_ids_boxes_classes_as_reference(case: dict) -> None:
    ours, theirs = _run_both(case)
    n_out = 0
    ids_seen = set()
    for k, (a, b) in enumerate(zip(ours, theirs, strict=True)):
        assert [x[0] for x in a] == [x[0] for x in b], f"frame {k + 1}: ids differ"
        assert [x[2] for x in a] == [x[2] for x in b], f"frame {k + 1}: classes differ"
        for (_, box_a, _), (_, box_b, _) in zip(a, b, strict=True):
            np.testing.assert_allclose(box_a, box_b, rtol=0, atol=1e-6)
        n_out += len(a)
        ids_seen.update(x[0] for x in a)
    # The sequence must really exercise the tracker: many outputs, several identities.
    assert n_out > 200 and len(ids_seen) >= 6
