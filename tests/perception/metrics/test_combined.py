"""Combined figures over sequences equal TrackEval's ``combine_sequences`` (counts first),
and differ from the unweighted mean of per-sequence figures."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from perception.errors import InputError
from perception.metrics import CLEAR, HOTA, Identity, build_sequence, score_arrays
from perception.metrics.combine import FIGURES, combine_counts, mean_of, sequence_counts

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    trackeval = pytest.importorskip("trackeval")
from test_metrics_trackeval_parity import _num_frames, _reference_data  # noqa: E402


def _ours(gt: np.ndarray, tracks: np.ndarray) -> tuple[dict, dict, dict]:
    seq = build_sequence(gt[:, 0], gt[:, 1], gt[:, 2:6], tracks[:, 0], tracks[:, 1],
                         tracks[:, 2:6], num_frames=_num_frames(gt, tracks))
    return CLEAR().eval_sequence(seq), Identity().eval_sequence(seq), HOTA().eval_sequence(seq)


# a short sequence and a long one, so that weighting by counts matters
PAIRS = [((0, dict(num_frames=15, max_objects=2)), (1, dict(num_frames=120, max_objects=8))),
         ((5, dict(num_frames=40, miss=0.4, fp_rate=2.0, switch_rate=0.08)),
          (6, dict(num_frames=80, miss=0.02, fp_rate=0.1)))]


@pytest.mark.parametrize("pair", range(len(PAIRS)))
def test_two_sequences_combine_as_trackeval(synth, pair: int) -> None:
    quiet = {"PRINT_CONFIG": False}
    te = {"CLEAR": trackeval.metrics.CLEAR(quiet), "Identity": trackeval.metrics.Identity(quiet),
          "HOTA": trackeval.metrics.HOTA()}
    te_res: dict = {name: {} for name in te}
    counts, per_seq = [], []
    for k, (seed, kw) in enumerate(PAIRS[pair]):
        gt, tracks = synth(seed, **kw)
        data = _reference_data(gt, tracks, _num_frames(gt, tracks))
        for name, metric in te.items():
            te_res[name][f"seq{k}"] = metric.eval_sequence(data)
        clear, ident, hota = _ours(gt, tracks)
        # JSON round trip: what a report stores is what the suite reads back
        counts.append(json.loads(json.dumps(sequence_counts(clear, ident, hota))))
        per_seq.append((float(ident["IDF1"]), float(np.mean(hota["HOTA"]))))
    want = {name: metric.combine_sequences(te_res[name]) for name, metric in te.items()}
    got = combine_counts(counts)
    assert set(got) == set(FIGURES)
    for key in ("MOTA", "MOTP", "IDSW", "Frag", "MT", "ML", "PT", "CLR_TP"):
        assert got[key] == want["CLEAR"][key], key
    assert (got["FP"], got["FN"]) == (want["CLEAR"]["CLR_FP"], want["CLEAR"]["CLR_FN"])
    for key in ("IDF1", "IDP", "IDR", "IDTP", "IDFP", "IDFN"):
        assert got[key] == want["Identity"][key], key
    for key in ("HOTA", "DetA", "AssA", "LocA", "DetRe", "DetPr", "AssRe", "AssPr"):
        # per-sequence HOTA already differs from TrackEval's in the last bits (summation
        # order inside the association sums); the combination adds nothing to that
        assert got[key] == pytest.approx(float(np.mean(want["HOTA"][key])), rel=0,
                                         abs=1e-12), key
    # the unweighted mean is another number
    mean_idf1 = mean_of(v for v, _ in per_seq)
    assert mean_idf1 == pytest.approx((per_seq[0][0] + per_seq[1][0]) / 2)
    assert abs(mean_idf1 - got["IDF1"]) > 1e-4


def test_one_sequence_combines_to_itself(synth) -> None:
    gt, tracks = synth(3)
    res = score_arrays(gt, tracks)["tracking"]
    got = combine_counts([res["counts"]])
    for key in FIGURES:
        assert got[key] == pytest.approx(res[key], rel=0, abs=1e-12), key
    assert "counts" not in res["per_class"]["person"]


def test_empty_sides_combine(synth) -> None:
    gt, tracks = synth(4)
    no_tracks = score_arrays(gt, tracks[:0])["tracking"]["counts"]
    no_gt = score_arrays(gt[:0], tracks)["tracking"]["counts"]
    got = combine_counts([no_tracks, no_gt])
    assert got["IDTP"] == 0 and got["IDF1"] == 0.0 and got["HOTA"] == 0.0
    assert got["FN"] == len(gt) and got["FP"] == len(tracks)


@pytest.mark.parametrize("bad", [[], [{}], [{"CLEAR": {}, "Identity": {}, "HOTA": {}}],
                                 [{"CLEAR": 1, "Identity": 2, "HOTA": 3}]])
def test_bad_counts_are_input_errors(bad: list) -> None:
    with pytest.raises(InputError):
        combine_counts(bad)


def test_mean_of() -> None:
    assert mean_of([1, None, 2]) == 1.5
    assert mean_of([None]) is None
