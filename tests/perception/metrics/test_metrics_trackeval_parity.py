"""Our CLEAR, Identity and HOTA equal TrackEval's (the real code, run in memory).

TrackEval is installed with ``pip install --no-deps trackeval==1.3.0`` (its metric code is the
authors' JonathonLuiten/TrackEval code with numpy-2 fixes; ``--no-deps`` keeps
opencv-python from replacing our headless cv2). Without it these tests are skipped.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    trackeval = pytest.importorskip("trackeval")
from trackeval.datasets._base_dataset import _BaseDataset  # noqa: E402
from trackeval.datasets.mot_challenge_2d_box import MotChallenge2DBox  # noqa: E402

from perception.metrics import CLEAR, HOTA, Identity, build_sequence, score_arrays  # noqa: E402

TOL = 1e-6
SEEDS = range(24)
VARIANTS = [  # (miss, fp_rate, switch_rate, noise)
    dict(miss=0.15, fp_rate=0.6, switch_rate=0.02, noise=0.12),
    dict(miss=0.4, fp_rate=2.0, switch_rate=0.08, noise=0.2),
    dict(miss=0.02, fp_rate=0.1, switch_rate=0.0, noise=0.04),
]


def _te_metrics():
    quiet = {"PRINT_CONFIG": False}
    return [trackeval.metrics.CLEAR(quiet), trackeval.metrics.Identity(quiet),
            trackeval.metrics.HOTA()]


def _reference_data(gt: np.ndarray, tracks: np.ndarray, num_frames: int) -> dict:
    """TrackEval's ``data`` dict built independently of our code (TrackEval's own IoU)."""
    gt_u, tr_u = np.unique(gt[:, 1].astype(int)), np.unique(tracks[:, 1].astype(int))
    data = {"gt_ids": [], "tracker_ids": [], "similarity_scores": []}
    for f in range(1, num_frames + 1):
        g, k = gt[gt[:, 0] == f], tracks[tracks[:, 0] == f]
        data["gt_ids"].append(np.searchsorted(gt_u, g[:, 1].astype(int)))
        data["tracker_ids"].append(np.searchsorted(tr_u, k[:, 1].astype(int)))
        data["similarity_scores"].append(
            _BaseDataset._calculate_box_ious(g[:, 2:6], k[:, 2:6], box_format="xywh"))
    data.update(num_timesteps=num_frames, num_gt_ids=len(gt_u), num_tracker_ids=len(tr_u),
                num_gt_dets=len(gt), num_tracker_dets=len(tracks), seq="synthetic")
    return data


def _assert_same(ours: dict, ref: dict, where: str) -> None:
    for key, want in ref.items():
        got = ours[key]
        assert np.allclose(np.asarray(got, float), np.asarray(want, float), rtol=0, atol=TOL), (
            f"{where}: {key} ours {got} TrackEval {want}")


def _num_frames(gt: np.ndarray, tracks: np.ndarray) -> int:
    return int(max(gt[:, 0].max(initial=0), tracks[:, 0].max(initial=0)))


@pytest.mark.parametrize("variant", range(len(VARIANTS)))
def test_every_field_equals_trackeval(synth, variant):
    """All of TrackEval's CLEAR / Identity / HOTA fields, per sequence, to 1e-6."""
    totals = {"IDSW": 0, "Frag": 0, "CLR_FP": 0, "CLR_FN": 0}
    for seed in SEEDS:
        gt, tracks = synth(seed, **VARIANTS[variant])
        n = _num_frames(gt, tracks)
        ref = _reference_data(gt, tracks, n)
        seq = build_sequence(gt[:, 0], gt[:, 1], gt[:, 2:6], tracks[:, 0], tracks[:, 1],
                             tracks[:, 2:6], num_frames=n)
        for ours_m, te_m in zip((CLEAR(), Identity(), HOTA()), _te_metrics(), strict=True):
            want = te_m.eval_sequence(ref)
            _assert_same(ours_m.eval_sequence(seq), want, f"seed {seed} {type(te_m).__name__}")
            for key in totals:
                totals[key] += int(want.get(key, 0))
    assert all(v > 0 for v in totals.values()) or variant == 2, totals  # cases are not trivial


def test_score_arrays_summary_equals_trackeval(synth):
    """The report's keys, from ``score_arrays`` with nothing filtered."""
    for seed in SEEDS:
        gt, tracks = synth(seed)
        ref = _reference_data(gt, tracks, _num_frames(gt, tracks))
        want = {}
        for m in _te_metrics():
            want.update(m.eval_sequence(ref))
        got = score_arrays(gt, tracks, min_visibility=0, min_height=0)["tracking"]
        for key, te_key in (("MOTA", "MOTA"), ("MOTP", "MOTP"), ("IDF1", "IDF1"),
                            ("IDSW", "IDSW"), ("Frag", "Frag"), ("FP", "CLR_FP"),
                            ("FN", "CLR_FN"), ("MT", "MT"), ("ML", "ML")):
            assert abs(got[key] - want[te_key]) <= TOL, (seed, key, got[key], want[te_key])
        for key in ("HOTA", "DetA", "AssA", "LocA"):
            assert abs(got[key] - np.mean(want[key])) <= TOL, (seed, key)


def test_empty_sides_equal_trackeval(synth):
    gt, tracks = synth(5)
    for g, t in ((gt, tracks[:0]), (gt[:0], tracks), (gt[:0], tracks[:0])):
        n = max(_num_frames(g, t), 1)
        ref = _reference_data(g, t, n)
        seq = build_sequence(g[:, 0], g[:, 1], g[:, 2:6], t[:, 0], t[:, 1], t[:, 2:6],
                             num_frames=n)
        for ours_m, te_m in zip((CLEAR(), Identity(), HOTA()), _te_metrics(), strict=True):
            _assert_same(ours_m.eval_sequence(seq), te_m.eval_sequence(ref), "empty")


def _trackeval_on_files(tmp_path, gt: np.ndarray, tracks: np.ndarray, dont_care: np.ndarray):
    """TrackEval's MOT17 reader and preprocessing on files; don't-care GT as 'distractor'."""
    te_gt = gt.copy()
    te_gt[:, 7] = np.where(dont_care, 8, 1)  # 8 = distractor; everything else pedestrian
    (tmp_path / "gt/seq/gt").mkdir(parents=True)
    (tmp_path / "tr/trk/data").mkdir(parents=True)
    np.savetxt(tmp_path / "gt/seq/gt/gt.txt", te_gt, delimiter=",", fmt="%.6f")
    np.savetxt(tmp_path / "tr/trk/data/seq.txt", tracks, delimiter=",", fmt="%.6f")
    ds = MotChallenge2DBox({
        "GT_FOLDER": str(tmp_path / "gt"), "TRACKERS_FOLDER": str(tmp_path / "tr"),
        "BENCHMARK": "MOT17", "SPLIT_TO_EVAL": "train", "SKIP_SPLIT_FOL": True,
        "SEQ_INFO": {"seq": _num_frames(gt, tracks)}, "TRACKERS_TO_EVAL": ["trk"],
        "PRINT_CONFIG": False})
    data = ds.get_preprocessed_seq_data(ds.get_raw_seq_data("trk", "seq"), "pedestrian")
    out = {}
    for m in _te_metrics():
        out.update(m.eval_sequence(data))
    return out


@pytest.mark.parametrize("seed", range(6))
def test_dont_care_preprocessing_equals_trackeval_mot17(synth, tmp_path, seed):
    """Don't-care GT is treated as TrackEval treats MOT17 distractors, read from files."""
    gt, tracks = synth(seed, visibility=True, fp_rate=1.0)
    gt, tracks = np.round(gt, 6), np.round(tracks, 6)
    ref = _trackeval_on_files(tmp_path, gt, tracks, gt[:, 8] < 0.25)
    got = score_arrays(gt, tracks, min_visibility=0.25, min_height=0)["tracking"]
    for key, te_key in (("MOTA", "MOTA"), ("MOTP", "MOTP"), ("IDF1", "IDF1"), ("IDSW", "IDSW"),
                        ("Frag", "Frag"), ("FP", "CLR_FP"), ("FN", "CLR_FN")):
        assert abs(got[key] - ref[te_key]) <= TOL, (key, got[key], ref[te_key])
    for key in ("HOTA", "DetA", "AssA"):
        assert abs(got[key] - np.mean(ref[key])) <= TOL, key
