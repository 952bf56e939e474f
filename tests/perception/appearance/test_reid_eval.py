"""Re-identification scores on hand-computed cases."""

from __future__ import annotations

import numpy as np
import pytest

from perception.appearance.reid_eval import average_precision, reid_scores


def test_average_precision_by_hand() -> None:
    # relevant at ranks 1 and 3: (1/1 + 2/3) / 2
    assert average_precision(np.array([True, False, True, False])) == pytest.approx(5 / 6)
    assert average_precision(np.array([False, True])) == pytest.approx(0.5)
    assert np.isnan(average_precision(np.array([False, False])))


def _unit(*angles_deg: float) -> np.ndarray:
    a = np.radians(angles_deg)
    return np.stack([np.cos(a), np.sin(a)], axis=1)


def test_group_gallery_with_a_frame_gap() -> None:
    # scene 0: identity A at frames 0, 1, 5 and its look-alike B at frames 0, 5;
    # scene 1: identity C far away in feature space (only in the "all" scope's gallery)
    f = _unit(0, 5, 30, 20, 60, 1)
    labels = np.array(["A", "A", "A", "B", "B", "C"])
    groups = np.array([0, 0, 0, 0, 0, 1])
    frames = np.array([0, 1, 5, 0, 5, 0])
    s = reid_scores(f, labels, groups, frames, min_gap=2)
    # query A@0 (0°): A@1 is too near in time; gallery A@5 (30°), B@0 (20°), B@5 (60°):
    #   ranking B@0, A@5, B@5 → AP 1/2, rank-1 miss
    # query A@1 (5°): gallery A@5 only as positive → same ranking: AP 1/2, miss
    # query A@5 (30°): gallery A@0 (0°), A@1 (5°), B@0 (20°), B@5 (60°):
    #   similarity order B@0 (10°), A@1 (25°), A@0 (30°), B@5 (30°: a tie with A@0)
    #   → relevant at ranks 2 and 3 whatever the tie: AP (1/2 + 2/3) / 2, miss
    # query B@0 (20°): A@0, A@1, A@5 and B@5 (60°): order A@5, A@1, A@0, B@5: AP 1/4, miss
    # query B@5 (60°): order A@5 (30°), B@0 (40°), ...: AP 1/2, miss
    expected_ap = [0.5, 0.5, (0.5 + 2 / 3) / 2, 0.25, 0.5]
    assert s["queries"] == 5
    assert s["rank1"] == 0.0
    assert s["mAP"] == pytest.approx(np.mean(expected_ap))


def test_a_constant_descriptor_scores_chance_not_reading_order() -> None:
    labels = np.repeat(np.arange(10), 10)
    frames = np.tile(np.arange(0, 40, 4), 10)
    feats = np.ones((100, 4)) / 2.0
    s = reid_scores(feats, labels, np.zeros(100), frames, min_gap=2)
    assert s["queries"] == 100
    assert s["rank1"] == pytest.approx(0.1, abs=0.05)  # 9 of 99 gallery crops match
    perfect = reid_scores(np.eye(10)[labels], labels, np.zeros(100), frames)
    assert perfect["rank1"] == 1.0 and perfect["mAP"] == 1.0


def test_scope_all_and_bad_scope() -> None:
    f = _unit(0, 5, 90, 95)
    labels, frames = np.array([1, 1, 2, 2]), np.array([0, 3, 0, 3])
    groups = np.array([0, 0, 1, 1])  # each scene alone has no negative: no query counts
    assert reid_scores(f, labels, groups, frames)["queries"] == 0
    s = reid_scores(f, labels, groups, frames, scope="all")
    assert s == {"rank1": 1.0, "mAP": 1.0, "queries": 4}
    with pytest.raises(ValueError, match="scope"):
        reid_scores(f, labels, groups, frames, scope="scene")
