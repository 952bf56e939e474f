"""Two targets crossing: distinct descriptors keep the IDs, equal ones swap them."""

from __future__ import annotations

import numpy as np
from tracking_helpers import box, frame, unit

from perception.tracking import Tracker, TrackerConfig


def _cross(features_equal: bool) -> tuple[int, int]:
    """Target A walks right from x = 100, B left from x = 300, on the same row; they meet
    at frame 26. The left detection always scores higher (so comes first). Returns the IDs
    on A and B at the end (None if not output)."""
    tr = Tracker(TrackerConfig(min_confidence=0.0))
    fa, fb = unit(0), (unit(0) if features_equal else unit(1))
    ids_a = ids_b = None
    for k in range(50):
        xa, xb = 100 + 4 * k, 300 - 4 * k
        boxes = [box(xa, 200), box(xb, 200)]
        feats = [fa, fb]
        scores = [0.95, 0.9] if xa <= xb else [0.9, 0.95]  # the left one first
        out = tr.update(*frame(boxes, feats, scores))
        by_x = {round((o.box[0] + o.box[2]) / 2): o.track_id for o in out}
        ids_a = min(by_x.items(), key=lambda kv: abs(kv[0] - xa))[1] if by_x else None
        ids_b = min(by_x.items(), key=lambda kv: abs(kv[0] - xb))[1] if by_x else None
    return ids_a, ids_b


def test_distinct_features_keep_ids() -> None:
    assert _cross(features_equal=False) == (1, 2)


def test_equal_features_swap_ids() -> None:
    # Equal descriptors tie the appearance costs; the assignment then follows detection
    # order (left first), so after the crossing the left target (B) gets track 1.
    ids = _cross(features_equal=True)
    assert ids == (2, 1)
    assert np.unique(ids).size == 2
