"""A plain, unoptimised deep SORT written straight from the reference's description
(nwojke/deep_sort: per-track Kalman filter with Cholesky solves, per-target cosine
distances, level-by-level cascade, the app's pre-processing). It imports nothing from
``perception.tracking``; the tests compare the optimised tracker with it."""

from __future__ import annotations

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

CHI2_4 = 9.4877
BIG = 1e5
WP, WV = 1.0 / 20, 1.0 / 160
F = np.eye(8)
for _i in range(4):
    F[_i, 4 + _i] = 1.0
H = np.eye(4, 8)


def kf_initiate(z):
    mean = np.r_[z, np.zeros_like(z)]
    std = [
        2 * WP * z[3],
        2 * WP * z[3],
        1e-2,
        2 * WP * z[3],
        10 * WV * z[3],
        10 * WV * z[3],
        1e-5,
        10 * WV * z[3],
    ]
    return mean, np.diag(np.square(std))


def kf_predict(mean, cov):
    sp = [WP * mean[3], WP * mean[3], 1e-2, WP * mean[3]]
    sv = [WV * mean[3], WV * mean[3], 1e-5, WV * mean[3]]
    q = np.diag(np.square(np.r_[sp, sv]))
    return np.dot(F, mean), np.linalg.multi_dot((F, cov, F.T)) + q


def kf_project(mean, cov):
    r = np.diag(np.square([WP * mean[3], WP * mean[3], 1e-1, WP * mean[3]]))
    return np.dot(H, mean), np.linalg.multi_dot((H, cov, H.T)) + r


def kf_update(mean, cov, z):
    pm, pc = kf_project(mean, cov)
    c, low = scipy.linalg.cho_factor(pc, lower=True, check_finite=False)
    gain = scipy.linalg.cho_solve((c, low), np.dot(cov, H.T).T, check_finite=False).T
    new_mean = mean + np.dot(z - pm, gain.T)
    return new_mean, cov - np.linalg.multi_dot((gain, pc, gain.T))


def kf_gating(mean, cov, zs):
    pm, pc = kf_project(mean, cov)
    chol = np.linalg.cholesky(pc)
    d = zs - pm
    zz = scipy.linalg.solve_triangular(chol, d.T, lower=True, check_finite=False)
    return np.sum(zz * zz, axis=0)


class Det:
    def __init__(self, tlwh, conf, feat, cls):
        self.tlwh = np.asarray(tlwh, dtype=np.float32)
        self.confidence = float(conf)
        self.feature = np.asarray(feat, dtype=np.float32)
        self.cls = int(cls)

    def xyah(self):
        r = self.tlwh.copy()
        r[:2] += r[2:] / 2
        r[2] /= r[3]
        return r


class Trk:
    def __init__(self, mean, cov, tid, det):
        self.mean, self.cov, self.id = mean, cov, tid
        self.hits, self.age, self.tsu = 1, 1, 0
        self.state = "tentative"
        self.features = [det.feature]
        self.votes = {det.cls: 1}

    def tlwh(self):
        r = self.mean[:4].copy()
        r[2] *= r[3]
        r[:2] -= r[2:] / 2
        return r


def iou(bbox, cands):
    tl = np.maximum(bbox[:2], cands[:, :2])
    br = np.minimum(bbox[:2] + bbox[2:], cands[:, :2] + cands[:, 2:])
    wh = np.maximum(0.0, br - tl)
    inter = wh.prod(axis=1)
    return inter / (bbox[2:].prod() + cands[:, 2:].prod(axis=1) - inter)


def assign(cost, thr, rows_idx, cols_idx):
    if len(rows_idx) == 0 or len(cols_idx) == 0:
        return [], list(rows_idx), list(cols_idx)
    cost[cost > thr] = thr + 1e-5
    r, c = linear_sum_assignment(cost)
    pairs = np.transpose(np.asarray([r, c]))
    m, ut, ud = [], [], []
    for j, d in enumerate(cols_idx):
        if j not in pairs[:, 1]:
            ud.append(d)
    for i, t in enumerate(rows_idx):
        if i not in pairs[:, 0]:
            ut.append(t)
    for i, j in pairs:
        if cost[i, j] > thr:
            ut.append(rows_idx[i])
            ud.append(cols_idx[j])
        else:
            m.append((rows_idx[i], cols_idx[j]))
    return m, ut, ud


def nms_order(tlwh, scores, max_overlap):
    if len(tlwh) == 0:
        return []
    b = tlwh.astype(np.float32)
    x1, y1, x2, y2 = b[:, 0], b[:, 1], b[:, 2] + b[:, 0], b[:, 3] + b[:, 1]
    area = (x2 - x1 + 1) * (y2 - y1 + 1)
    idxs = np.argsort(scores)
    pick = []
    while len(idxs) > 0:
        last = len(idxs) - 1
        i = idxs[last]
        pick.append(i)
        w = np.maximum(
            0, np.minimum(x2[i], x2[idxs[:last]]) - np.maximum(x1[i], x1[idxs[:last]]) + 1
        )
        h = np.maximum(
            0, np.minimum(y2[i], y2[idxs[:last]]) - np.maximum(y1[i], y1[idxs[:last]]) + 1
        )
        ov = (w * h) / area[idxs[:last]]
        idxs = np.delete(idxs, np.concatenate(([last], np.where(ov > max_overlap)[0])))
    return pick


class SlowDeepSort:
    def __init__(
        self,
        max_cosine_distance=0.2,
        nn_budget=None,
        max_age=30,
        n_init=3,
        max_iou_distance=0.7,
        min_confidence=0.8,
        nms_max_overlap=1.0,
        min_height=0,
    ):
        self.thr, self.budget = max_cosine_distance, nn_budget
        self.max_age, self.n_init, self.max_iou = max_age, n_init, max_iou_distance
        self.min_conf, self.nms, self.min_h = min_confidence, nms_max_overlap, min_height
        self.tracks, self.samples, self.next_id = [], {}, 1

    def frame(self, rows):
        """rows: (N, 4 + 1 + 1 + D) tlwh, conf, cls, feature. Returns [(id, tlwh, cls)]."""
        dets = [Det(r[0:4], r[4], r[6:], r[5]) for r in rows if not r[3] < self.min_h]
        dets = [d for d in dets if d.confidence >= self.min_conf]
        order = nms_order(
            np.array([d.tlwh for d in dets]).reshape(-1, 4),
            np.array([d.confidence for d in dets]),
            self.nms,
        )
        dets = [dets[i] for i in order]
        for t in self.tracks:
            t.mean, t.cov = kf_predict(t.mean, t.cov)
            t.age += 1
            t.tsu += 1
        self._update(dets)
        out = []
        for t in self.tracks:
            if t.state == "confirmed" and t.tsu <= 1:
                best = max(t.votes.values())
                out.append((t.id, t.tlwh(), min(c for c, v in t.votes.items() if v == best)))
        return out

    def _appearance(self, track_idx, det_idx, dets):
        cost = np.zeros((len(track_idx), len(det_idx)))
        fb = np.array([dets[j].feature for j in det_idx])
        fb = fb / np.linalg.norm(fb, axis=1, keepdims=True)
        zs = np.asarray([dets[j].xyah() for j in det_idx])
        for row, i in enumerate(track_idx):
            t = self.tracks[i]
            fa = np.asarray(self.samples[t.id])
            fa = fa / np.linalg.norm(fa, axis=1, keepdims=True)
            cost[row, :] = (1.0 - np.dot(fa, fb.T)).min(axis=0)
            cost[row, kf_gating(t.mean, t.cov, zs) > CHI2_4] = BIG
        return cost

    def _iou_cost(self, track_idx, det_idx, dets):
        cost = np.zeros((len(track_idx), len(det_idx)))
        for row, i in enumerate(track_idx):
            t = self.tracks[i]
            if t.tsu > 1:
                cost[row, :] = BIG
                continue
            cost[row, :] = 1.0 - iou(t.tlwh(), np.asarray([dets[j].tlwh for j in det_idx]))
        return cost

    def _update(self, dets):
        confirmed = [i for i, t in enumerate(self.tracks) if t.state == "confirmed"]
        unconfirmed = [i for i, t in enumerate(self.tracks) if t.state != "confirmed"]
        unmatched_d = list(range(len(dets)))
        matches_a = []
        for level in range(self.max_age):
            if len(unmatched_d) == 0:
                break
            lvl = [k for k in confirmed if self.tracks[k].tsu == 1 + level]
            if len(lvl) == 0:
                continue
            cost = self._appearance(lvl, unmatched_d, dets) if unmatched_d else None
            m, _, unmatched_d = assign(cost, self.thr, lvl, unmatched_d)
            matches_a += m
        unmatched_a = list(set(confirmed) - set(k for k, _ in matches_a))
        cand = unconfirmed + [k for k in unmatched_a if self.tracks[k].tsu == 1]
        unmatched_a = [k for k in unmatched_a if self.tracks[k].tsu != 1]
        if cand and unmatched_d:
            m_b, ut_b, unmatched_d = assign(
                self._iou_cost(cand, unmatched_d, dets), self.max_iou, cand, unmatched_d
            )
        else:
            m_b, ut_b = [], cand
        for ti, di in matches_a + m_b:
            t, d = self.tracks[ti], dets[di]
            t.mean, t.cov = kf_update(t.mean, t.cov, d.xyah())
            t.features.append(d.feature)
            t.votes[d.cls] = t.votes.get(d.cls, 0) + 1
            t.hits += 1
            t.tsu = 0
            if t.state == "tentative" and t.hits >= self.n_init:
                t.state = "confirmed"
        for ti in set(unmatched_a + ut_b):
            t = self.tracks[ti]
            if t.state == "tentative" or t.tsu > self.max_age:
                t.state = "deleted"
        for di in unmatched_d:
            mean, cov = kf_initiate(dets[di].xyah())
            self.tracks.append(Trk(mean, cov, self.next_id, dets[di]))
            self.next_id += 1
        self.tracks = [t for t in self.tracks if t.state != "deleted"]
        active = [t.id for t in self.tracks if t.state == "confirmed"]
        for t in self.tracks:
            if t.state != "confirmed":
                continue
            for f in t.features:
                self.samples.setdefault(t.id, []).append(f)
                if self.budget is not None:
                    self.samples[t.id] = self.samples[t.id][-self.budget :]
            t.features = []
        self.samples = {k: self.samples[k] for k in active}
