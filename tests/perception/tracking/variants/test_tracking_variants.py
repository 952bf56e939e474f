"""Tracker variants: ID sequences on hand-made detections, peer equality, StrongSORT's
upgrades off = deep SORT, the registry, ego-motion warps and transform files."""

from __future__ import annotations

import numpy as np
import pytest

from perception.errors import InputError
from perception.tracking.bench import make_frames
from perception.tracking.ego_motion import read_transforms, warp_xyah_states, warp_xyxy_states
from perception.tracking.peers import peer_status, run_ours, run_peer
from perception.tracking.registry import BUILTIN_TRACKERS, build_tracker, build_variant
from perception.tracking.variants.bytetrack import ByteTrackConfig
from perception.tracking.variants.sort import SortConfig


def _scene() -> list[tuple[np.ndarray, np.ndarray]]:
    """Two walkers (A at x≈100, B at x≈400) moving right 5 px a frame; B is missed in
    frames 5 and 6; C appears at x≈700 from frame 4 with a low score (0.4)."""
    frames = []
    for k in range(10):
        boxes, scores = [[100 + 5 * k, 200, 140 + 5 * k, 300]], [0.9]
        if k not in (4, 5):
            boxes.append([400 + 5 * k, 210, 440 + 5 * k, 310])
            scores.append(0.9)
        if k >= 3:
            boxes.append([700, 220, 740, 320])
            scores.append(0.4)
        frames.append((np.array(boxes, float), np.array(scores)))
    return frames


def _ids(kind: str, config: dict) -> list[list[int]]:
    tracker = build_variant(kind, config)
    out = []
    for boxes, scores in _scene():
        tracks = tracker.update(boxes, scores, np.zeros(len(scores), int), None)
        out.append(sorted(t.track_id for t in tracks))
    return out


SETTINGS = {"min_confidence": 0.3, "max_age": 30, "n_init": 3, "max_iou_distance": 0.7}


def test_sort_id_sequence() -> None:
    # ids at the third match (A 1, B 2); B survives its two misses unseen; C (score 0.4
    # >= min_confidence) is confirmed in frame 5, before B is back: it takes id 3.
    assert _ids("sort", SETTINGS) == [
        [], [], [1, 2], [1, 2], [1], [1, 3], [1, 2, 3], [1, 2, 3], [1, 2, 3], [1, 2, 3]]


def test_bytetrack_id_sequence() -> None:
    # C (0.4) is below the high threshold (0.6): it never starts a track.
    assert _ids("bytetrack", SETTINGS) == [
        [], [], [1, 2], [1, 2], [1], [1], [1, 2], [1, 2], [1, 2], [1, 2]]


@pytest.mark.parametrize("kind", ["deepsort", "strongsort"])
def test_appearance_variants_id_sequence(kind: str) -> None:
    # ids at creation, ties in score to the later detection first (B 1, A 2, as the
    # reference); B is output on its first miss (frame 4), not its second; C (id 3 since
    # frame 3) is confirmed in frame 5.
    assert _ids(kind, SETTINGS) == [
        [], [], [1, 2], [1, 2], [1, 2], [2, 3], [1, 2, 3], [1, 2, 3], [1, 2, 3], [1, 2, 3]]


def test_strongsort_with_upgrades_off_is_deepsort() -> None:
    frames = make_frames(5, 120, seed=2)
    off = {"min_confidence": 0.0, "ema_alpha": 0.0, "nsa": False, "cascade": True,
           "lambda_motion": 0.0}
    rows = {}
    for kind, cfg in (("deepsort", {"min_confidence": 0.0}), ("strongsort", off)):
        tracker = build_variant(kind, cfg)
        rows[kind] = [(o.track_id, o.tlwh) for f in frames for o in tracker.update_tlwh(*f)]
    assert rows["deepsort"] == rows["strongsort"] and len(rows["deepsort"]) > 500


def test_registry() -> None:
    assert set(BUILTIN_TRACKERS) >= {"deepsort", "sort", "bytetrack", "strongsort"}
    assert build_tracker("none", {}) is None
    with pytest.raises(InputError, match="not one of"):
        build_tracker("kalman", {})
    with pytest.raises(InputError, match="n_init"):
        build_tracker("sort", {"n_init": 0})
    # every variant behind the plug-in signature: (N, 6) boxes, features, image
    boxes = np.array([[10.0, 10.0, 50.0, 90.0, 0.9, 0.0]])
    for kind in BUILTIN_TRACKERS:
        adapter = build_tracker(kind, {"n_init": 1})
        assert adapter.supports_ego_motion
        adapter.apply_ego_motion(np.eye(3))
        for _ in range(3):  # confirmed by the third frame, whatever the variant's rule
            out = adapter.update(boxes, np.ones((1, 8), np.float32), None)
        assert [t.track_id for t in out] == [1], kind


def _peer_frames(n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    out = []
    for tlwh, _, _, _ in make_frames(n, 200, seed=seed):
        keep = rng.random(n) > 0.15  # misses
        boxes = np.c_[tlwh[:, :2], tlwh[:, :2] + tlwh[:, 2:]]
        out.append((boxes[keep], rng.uniform(0.1, 1.0, n)[keep]))  # low and high scores
    return out


@pytest.mark.skipif(not peer_status()[0], reason=peer_status()[1])
@pytest.mark.parametrize("kind", ["sort", "bytetrack"])
@pytest.mark.parametrize("n", [5, 20])
def test_same_tracks_as_the_trackers_package(kind: str, n: int, tmp_path) -> None:
    from perception.mot_io import read_detections

    frames = _peer_frames(n, seed=n + 7)
    # through a MOTChallenge detection file, as `perception track` reads it
    path = tmp_path / "det.txt"
    lines = [f"{k},-1,{b[0]:.3f},{b[1]:.3f},{b[2] - b[0]:.3f},{b[3] - b[1]:.3f},{s:.4f},-1,-1,-1"
             for k, (bs, ss) in enumerate(frames, 1) for b, s in zip(bs, ss, strict=True)]
    path.write_text("\n".join(lines) + "\n")
    det = read_detections(path)
    frames = []
    for k in range(1, 201):
        rows = det[det[:, 0] == k]
        frames.append((np.c_[rows[:, 2:4], rows[:, 2:4] + rows[:, 4:6]], rows[:, 6]))
    config = SortConfig() if kind == "sort" else ByteTrackConfig()
    ours, peer = run_ours(kind, config, frames), run_peer(kind, config, frames)
    assert len(ours) > 100 * n * 0.5
    assert ours == peer


def test_warp_identity_and_translation() -> None:
    xyah = np.array([[320.0, 240.0, 0.5, 100.0, 2.0, -1.0, 0.0, 0.5]])
    assert np.allclose(warp_xyah_states(xyah, np.eye(3)), xyah)
    shift = np.array([[1.0, 0, 12.0], [0, 1.0, -3.0], [0, 0, 1.0]])
    moved = warp_xyah_states(xyah, shift)
    assert np.allclose(moved[0, :2], [332.0, 237.0]) and np.allclose(moved[0, 2:], xyah[0, 2:])
    xyxy = np.array([[100.0, 100.0, 140.0, 200.0, 1.0, 0.0, 3.0, 0.0]])
    zoom = np.diag([2.0, 2.0, 1.0])
    out = warp_xyxy_states(xyxy, zoom)
    assert np.allclose(out[0, :4], [200.0, 200.0, 280.0, 400.0])
    assert np.allclose(out[0, 4:], [2.0, 0.0, 6.0, 0.0])


def test_transform_file(tmp_path) -> None:
    good = tmp_path / "ego.txt"
    good.write_text("2,1,0,5,0,1,0,0,0,1\n")
    got = read_transforms(good)
    assert list(got) == [2] and got[2][0, 2] == 5.0
    bad = tmp_path / "bad.txt"
    bad.write_text("1,1,0,0\n")
    with pytest.raises(InputError, match="bad.txt, line 1"):
        read_transforms(bad)
