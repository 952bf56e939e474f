"""Identity metrics (IDF1, IDP, IDR), defined exactly as TrackEval's Identity.

GT ids and tracker ids are matched one-to-one for the whole sequence (Hungarian assignment
minimising ID false negatives plus ID false positives); a frame's GT box counts as an IDTP
when the tracker id matched to its GT id covers it with IoU >= ``threshold``.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from perception.metrics.sequence import Sequence


class Identity:
    """ID metrics of one :class:`Sequence`; ``eval_sequence`` returns TrackEval's fields."""

    integer_fields = ("IDTP", "IDFN", "IDFP")
    float_fields = ("IDF1", "IDR", "IDP")

    def __init__(self, threshold: float = 0.5) -> None:
        """``threshold``: minimum IoU for a GT box and a tracker box to count as one object."""
        self.threshold = float(threshold)

    def eval_sequence(self, seq: Sequence) -> dict[str, float]:
        """``IDTP``, ``IDFN``, ``IDFP`` (detection counts) and ``IDF1``, ``IDR``, ``IDP``."""
        res: dict[str, float] = dict.fromkeys(self.integer_fields + self.float_fields, 0)
        if seq.num_tracker_dets == 0:
            res["IDFN"] = seq.num_gt_dets
            return res
        if seq.num_gt_dets == 0:
            res["IDFP"] = seq.num_tracker_dets
            return res

        n_gt, n_tr = seq.num_gt_ids, seq.num_tracker_ids
        gt_all = np.concatenate(seq.gt_ids)
        tr_all = np.concatenate(seq.tracker_ids)
        gt_count = np.bincount(gt_all, minlength=n_gt).astype(float)
        tr_count = np.bincount(tr_all, minlength=n_tr).astype(float)
        pair_g, pair_t = [], []
        for gt_t, tr_t, sim in zip(seq.gt_ids, seq.tracker_ids, seq.similarity, strict=True):
            r, c = np.nonzero(sim >= self.threshold)
            pair_g.append(gt_t[r])
            pair_t.append(tr_t[c])
        overlap = np.bincount(np.concatenate(pair_g) * n_tr + np.concatenate(pair_t),
                              minlength=n_gt * n_tr).astype(float).reshape(n_gt, n_tr)

        # (n_gt + n_tr) square cost: a GT id matched to a tracker id, or left unmatched
        # (its own dummy column), likewise a tracker id; the 1e10 entries forbid the rest.
        size = n_gt + n_tr
        fn = np.zeros((size, size))
        fp = np.zeros((size, size))
        fp[n_gt:, :n_tr] = 1e10
        fn[:n_gt, n_tr:] = 1e10
        fn[:n_gt, :n_tr] = gt_count[:, None] - overlap
        fn[np.arange(n_gt), n_tr + np.arange(n_gt)] = gt_count
        fp[:n_gt, :n_tr] = tr_count[None, :] - overlap
        fp[n_gt + np.arange(n_tr), np.arange(n_tr)] = tr_count
        rows, cols = linear_sum_assignment(fn + fp)
        idfn = int(fn[rows, cols].sum())
        idfp = int(fp[rows, cols].sum())
        res.update(IDFN=idfn, IDFP=idfp, IDTP=int(gt_count.sum() - idfn))
        return self._final(res)

    @staticmethod
    def _final(res: dict[str, float]) -> dict[str, float]:
        tp, fn, fp = res["IDTP"], res["IDFN"], res["IDFP"]
        res["IDR"] = tp / max(1.0, tp + fn)
        res["IDP"] = tp / max(1.0, tp + fp)
        res["IDF1"] = tp / max(1.0, tp + 0.5 * fp + 0.5 * fn)
        return res
