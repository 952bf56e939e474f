"""CLEAR MOT metrics (MOTA, MOTP, IDSW, Frag, MT/PT/ML), defined exactly as TrackEval's CLEAR.

Per frame, GT and tracker boxes are matched by Hungarian assignment maximising
``1000 * continues_previous_frame_match + IoU`` over pairs with IoU >= ``threshold``; an ID
switch is a matched GT whose tracker id differs from the one it was last matched to (any
number of frames before); a fragmentation is a GT track resuming after an interruption.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from perception.metrics.sequence import Sequence

_EPS = np.finfo(float).eps


class CLEAR:
    """CLEAR metrics of one :class:`Sequence`; ``eval_sequence`` returns TrackEval's fields."""

    integer_fields = ("CLR_TP", "CLR_FN", "CLR_FP", "IDSW", "MT", "PT", "ML", "Frag", "CLR_Frames")
    float_fields = ("MOTA", "MOTP", "MODA", "CLR_Re", "CLR_Pr", "MTR", "PTR", "MLR", "sMOTA",
                    "CLR_F1", "FP_per_frame", "MOTAL", "MOTP_sum")

    def __init__(self, threshold: float = 0.5) -> None:
        """``threshold``: minimum IoU for a true positive (TrackEval default 0.5)."""
        self.threshold = float(threshold)

    def eval_sequence(self, seq: Sequence) -> dict[str, float]:
        """Counts (``CLR_TP``, ``CLR_FN``, ``CLR_FP``, ``IDSW``, ``Frag``, ``MT``, ``PT``, ``ML``)
        and ratios (``MOTA``, ``MOTP`` = mean IoU of matches, ``MODA``, ``CLR_Re``, ...)."""
        res: dict[str, float] = dict.fromkeys(self.integer_fields + self.float_fields, 0)
        # An empty side returns early with only these fields set, exactly as TrackEval does
        # (so MOTA is 0, not negative, for a sequence without ground truth).
        if seq.num_tracker_dets == 0:
            res.update(CLR_FN=seq.num_gt_dets, ML=seq.num_gt_ids, MLR=1.0)
            return res
        if seq.num_gt_dets == 0:
            res.update(CLR_FP=seq.num_tracker_dets, MLR=1.0)
            return res

        n = seq.num_gt_ids
        gt_seen = np.zeros(n)  # frames each GT id is present
        gt_matched = np.zeros(n)  # frames each GT id is matched
        gt_starts = np.zeros(n)  # times each GT id starts being tracked (Frag = starts - 1)
        last_match = np.full(n, np.nan)  # tracker id last matched to each GT id, ever
        prev_match = np.full(n, np.nan)  # tracker id matched in the previous frame only
        tp = fn = fp = idsw = 0
        motp_sum = 0.0
        for gt_t, tr_t, sim in zip(seq.gt_ids, seq.tracker_ids, seq.similarity, strict=True):
            if len(gt_t) == 0:
                fp += len(tr_t)
                continue
            gt_seen[gt_t] += 1
            if len(tr_t) == 0:
                fn += len(gt_t)
                continue
            score = 1000.0 * (tr_t[None, :] == prev_match[gt_t][:, None]) + sim
            score[sim < self.threshold - _EPS] = 0.0
            rows, cols = linear_sum_assignment(-score)
            ok = score[rows, cols] > _EPS
            rows, cols = rows[ok], cols[ok]
            m_gt, m_tr = gt_t[rows], tr_t[cols]

            before = last_match[m_gt]
            idsw += int(np.sum(~np.isnan(before) & (m_tr != before)))
            gt_matched[m_gt] += 1
            was_untracked = np.isnan(prev_match)
            last_match[m_gt] = m_tr
            prev_match[:] = np.nan
            prev_match[m_gt] = m_tr
            gt_starts += was_untracked & ~np.isnan(prev_match)

            tp += len(m_gt)
            fn += len(gt_t) - len(m_gt)
            fp += len(tr_t) - len(m_gt)
            motp_sum += float(sim[rows, cols].sum())

        ratio = gt_matched[gt_seen > 0] / gt_seen[gt_seen > 0]
        mt = int(np.sum(ratio > 0.8))
        pt = int(np.sum(ratio >= 0.2)) - mt
        res.update(CLR_TP=tp, CLR_FN=fn, CLR_FP=fp, IDSW=idsw, MT=mt, PT=pt, ML=n - mt - pt,
                   Frag=int(np.sum(gt_starts[gt_starts > 0] - 1)), MOTP_sum=motp_sum,
                   CLR_Frames=seq.num_frames)
        return self._final(res)

    @staticmethod
    def _final(res: dict[str, float]) -> dict[str, float]:
        """Ratios from the counts (TrackEval's ``_compute_final_fields``)."""
        tp, fn, fp, idsw = res["CLR_TP"], res["CLR_FN"], res["CLR_FP"], res["IDSW"]
        gt_dets = max(1.0, tp + fn)
        num_ids = res["MT"] + res["PT"] + res["ML"]
        res["MTR"] = res["MT"] / max(1.0, num_ids)
        res["PTR"] = res["PT"] / max(1.0, num_ids)
        res["MLR"] = res["ML"] / max(1.0, num_ids)
        res["CLR_Re"] = tp / gt_dets
        res["CLR_Pr"] = tp / max(1.0, tp + fp)
        res["MODA"] = (tp - fp) / gt_dets
        res["MOTA"] = (tp - fp - idsw) / gt_dets
        res["MOTP"] = res["MOTP_sum"] / max(1.0, tp)
        res["sMOTA"] = (res["MOTP_sum"] - fp - idsw) / gt_dets
        res["CLR_F1"] = tp / max(1.0, tp + 0.5 * fn + 0.5 * fp)
        res["FP_per_frame"] = fp / max(1.0, res["CLR_Frames"])
        safe_log_idsw = np.log10(idsw) if idsw > 0 else idsw
        res["MOTAL"] = (tp - fp - safe_log_idsw) / gt_dets
        return res
