"""HOTA (Higher Order Tracking Accuracy) and its parts, defined exactly as TrackEval's HOTA.

For each localisation threshold ``alpha`` in 0.05, 0.10, ... 0.95, per frame GT and tracker
boxes are matched by Hungarian assignment maximising ``global_alignment(id pair) * IoU``;
pairs with IoU >= alpha are true positives. ``DetA = TP / (TP + FN + FP)``, ``AssA`` is the
TP-weighted association Jaccard of the matched id pairs, ``HOTA = sqrt(DetA * AssA)``, and
``LocA`` the mean IoU of the TPs. Summary values are the means over the 19 alphas.
See Luiten et al., IJCV 2021 (doi:10.1007/s11263-020-01375-2).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from perception.metrics.sequence import Sequence

_EPS = np.finfo(float).eps
ALPHAS = np.arange(0.05, 0.99, 0.05)
"""``(19,)`` localisation thresholds, as TrackEval builds them."""


class HOTA:
    """HOTA metrics of one :class:`Sequence`; array fields have one value per alpha ``(19,)``."""

    array_fields = ("HOTA", "DetA", "AssA", "DetRe", "DetPr", "AssRe", "AssPr", "LocA", "OWTA",
                    "HOTA_TP", "HOTA_FN", "HOTA_FP")
    float_fields = ("HOTA(0)", "LocA(0)", "HOTALocA(0)")

    def eval_sequence(self, seq: Sequence) -> dict[str, np.ndarray | float]:
        """Per-alpha arrays (``HOTA``, ``DetA``, ``AssA``, ``LocA``, ``HOTA_TP``, ...)."""
        n_a = len(ALPHAS)
        res: dict = {f: np.zeros(n_a) for f in self.array_fields}
        res.update(dict.fromkeys(self.float_fields, 0.0))
        if seq.num_tracker_dets == 0 or seq.num_gt_dets == 0:
            res["HOTA_FN"] = float(seq.num_gt_dets) * np.ones(n_a)
            res["HOTA_FP"] = float(seq.num_tracker_dets) * np.ones(n_a)
            res["LocA"] = np.ones(n_a)
            res["LocA(0)"] = 1.0
            return res

        n_gt, n_tr = seq.num_gt_ids, seq.num_tracker_ids
        gt_count = np.bincount(np.concatenate(seq.gt_ids), minlength=n_gt).astype(float)
        tr_count = np.bincount(np.concatenate(seq.tracker_ids), minlength=n_tr).astype(float)

        # Global alignment between ids: per frame, a soft IoU of each pair, summed over frames.
        potential = np.zeros((n_gt, n_tr))
        for gt_t, tr_t, sim in zip(seq.gt_ids, seq.tracker_ids, seq.similarity, strict=True):
            if sim.size == 0:
                continue
            denom = sim.sum(0)[None, :] + sim.sum(1)[:, None] - sim
            soft = np.zeros_like(sim)
            ok = denom > _EPS
            soft[ok] = sim[ok] / denom[ok]
            potential[np.ix_(gt_t, tr_t)] += soft  # ids are unique within a frame
        alignment = potential / (gt_count[:, None] + tr_count[None, :] - potential)

        # One Hungarian matching per frame serves every alpha.
        m_gt, m_tr, m_sim = [], [], []
        for gt_t, tr_t, sim in zip(seq.gt_ids, seq.tracker_ids, seq.similarity, strict=True):
            if sim.size == 0:
                continue
            rows, cols = linear_sum_assignment(-(alignment[np.ix_(gt_t, tr_t)] * sim))
            m_gt.append(gt_t[rows])
            m_tr.append(tr_t[cols])
            m_sim.append(sim[rows, cols])
        if not m_gt:  # no frame holds both: every GT box a miss, every track box a FP
            m_gt, m_tr, m_sim = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)], [np.zeros(0)]
        m_gt, m_tr, m_sim = np.concatenate(m_gt), np.concatenate(m_tr), np.concatenate(m_sim)

        hit = m_sim[None, :] >= ALPHAS[:, None] - _EPS  # (A, P) match counts as TP at alpha
        tp = hit.sum(1).astype(float)
        res["HOTA_TP"] = tp
        res["HOTA_FN"] = seq.num_gt_dets - tp
        res["HOTA_FP"] = seq.num_tracker_dets - tp
        res["LocA"] = np.maximum(1e-10, (hit * m_sim[None, :]).sum(1)) / np.maximum(1e-10, tp)

        # Association: TP counts of each matched id pair, at each alpha.
        pairs, pair_of = np.unique(m_gt * n_tr + m_tr, return_inverse=True)
        counts = np.zeros((len(ALPHAS), len(pairs)))
        for a in range(len(ALPHAS)):
            counts[a] = np.bincount(pair_of[hit[a]], minlength=len(pairs))
        g_cnt, t_cnt = gt_count[pairs // n_tr][None, :], tr_count[pairs % n_tr][None, :]
        weight = np.maximum(1.0, tp)
        res["AssA"] = np.sum(counts * counts / np.maximum(1.0, g_cnt + t_cnt - counts), 1) / weight
        res["AssRe"] = np.sum(counts * counts / np.maximum(1.0, g_cnt), 1) / weight
        res["AssPr"] = np.sum(counts * counts / np.maximum(1.0, t_cnt), 1) / weight
        return self._final(res)

    @staticmethod
    def _final(res: dict) -> dict:
        tp, fn, fp = res["HOTA_TP"], res["HOTA_FN"], res["HOTA_FP"]
        res["DetRe"] = tp / np.maximum(1.0, tp + fn)
        res["DetPr"] = tp / np.maximum(1.0, tp + fp)
        res["DetA"] = tp / np.maximum(1.0, tp + fn + fp)
        res["HOTA"] = np.sqrt(res["DetA"] * res["AssA"])
        res["OWTA"] = np.sqrt(res["DetRe"] * res["AssA"])
        res["HOTA(0)"] = float(res["HOTA"][0])
        res["LocA(0)"] = float(res["LocA"][0])
        res["HOTALocA(0)"] = res["HOTA(0)"] * res["LocA(0)"]
        return res
