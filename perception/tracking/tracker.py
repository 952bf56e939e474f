"""The deep SORT multi-target tracker (Wojke et al. 2017), batched over tracks.

Per frame, as the reference ``Tracker.predict`` + ``Tracker.update``: Kalman prediction;
a matching cascade of confirmed tracks against detections by appearance (gated by the
Mahalanobis distance), most recently updated tracks first; IoU matching of tentative
tracks and of confirmed ones missed only last frame; Kalman updates, misses, new tentative
tracks for unmatched detections (IDs from 1, in detection order), deletion; and gallery
updates. Results equal the reference's; only the arithmetic is stacked so that one numpy
call serves all tracks.
"""

from __future__ import annotations

import numpy as np

from perception.tracking import linear_assignment as la
from perception.tracking.config import TrackerConfig
from perception.tracking.detection import Detections, xyxy_to_tlwh
from perception.tracking.ground_projection import CameraModel, ground_positions
from perception.tracking.iou_matching import iou_cost
from perception.tracking.kalman_filter import CHI2INV95, KalmanFilter
from perception.tracking.nn_matching import GalleryMetric
from perception.tracking.preprocessing import preprocess
from perception.tracking.track import TrackOutput, TrackRecord, TrackState

_BLAS_PINNED: list[object] = []


def _pin_blas(threads: int | None) -> None:
    """Limit numpy's and scipy's BLAS pools to ``threads``, once per process."""
    if threads is None or _BLAS_PINNED:
        return
    from threadpoolctl import threadpool_limits

    _BLAS_PINNED.append(threadpool_limits(limits=threads, user_api="blas"))


def state_to_tlwh(mean: np.ndarray) -> np.ndarray:
    """``(T, 8)`` Kalman states → ``(T, 4)`` top-left x, y, width, height (px)."""
    ret = mean[:, :4].copy()
    ret[:, 2] *= ret[:, 3]
    ret[:, :2] -= ret[:, 2:] / 2
    return ret


class Tracker:
    """deep SORT with the reference application's pre-processing.

    Args:
        config: parameters (defaults: the reference application's).

    Attributes:
        tracks: live tracks, oldest first (the reference's order).
    """

    def __init__(self, config: TrackerConfig | None = None) -> None:
        self.config = config if config is not None else TrackerConfig()
        _pin_blas(self.config.blas_threads)
        self.kf = KalmanFilter()
        self.metric = GalleryMetric(self.config.max_cosine_distance, self.config.nn_budget)
        self.tracks: list[TrackRecord] = []
        self._mean = np.zeros((0, 8))
        self._cov = np.zeros((0, 8, 8))
        self._next_id = 1

    # ------------------------------------------------------------------ public API
    def update(
        self,
        boxes: np.ndarray,
        scores: np.ndarray,
        classes: np.ndarray,
        features: np.ndarray | None,
        camera: CameraModel | None = None,
    ) -> list[TrackOutput]:
        """Pre-process, predict and update for one frame; return its output tracks.

        Args:
            boxes: ``(N, 4)`` x1, y1, x2, y2 float px.
            scores: ``(N,)`` detector confidences.
            classes: ``(N,)`` int class indices.
            features: ``(N, D)`` appearance descriptors (any scale, non-zero), or ``None``
                for a constant descriptor (IoU-like appearance).
            camera: calibration for ``ground_xy`` this frame (default: ``config.camera``).

        Returns:
            Confirmed tracks updated this frame or missed only this frame, oldest first.
        """
        return self.update_tlwh(xyxy_to_tlwh(boxes), scores, classes, features, camera)

    def update_tlwh(
        self,
        tlwh: np.ndarray,
        scores: np.ndarray,
        classes: np.ndarray,
        features: np.ndarray | None,
        camera: CameraModel | None = None,
    ) -> list[TrackOutput]:
        """As :meth:`update` with boxes ``(N, 4)`` as top-left x, y, width, height (px)."""
        tlwh = np.asarray(tlwh, dtype=np.float64)
        if tlwh.ndim != 2 or tlwh.shape[1] != 4:
            tlwh = tlwh.reshape(-1, 4)
        n = len(tlwh)
        scores = np.asarray(scores, dtype=np.float64)
        classes = np.asarray(classes)
        if features is None:
            features = np.ones((n, 1), dtype=np.float32)
        features = np.asarray(features, dtype=np.float32)
        if (
            scores.shape != (n,)
            or classes.shape != (n,)
            or features.ndim != 2
            or len(features) != n
        ):
            raise ValueError(
                f"expected boxes (N, 4), scores (N,), classes (N,), features (N, D); got "
                f"{tlwh.shape}, {scores.shape}, {classes.shape}, {features.shape}"
            )
        cfg = self.config
        keep = preprocess(
            tlwh, scores, cfg.min_confidence, cfg.nms_max_overlap, cfg.min_detection_height
        )
        dets = Detections(
            tlwh[keep].astype(np.float32),
            scores[keep],
            classes[keep].astype(np.int64),
            features[keep],
        )
        self.predict()
        self.step(dets)
        return self.outputs(camera)

    def predict(self) -> None:
        """Propagate every track one frame (call once per frame, before :meth:`step`)."""
        if not self.tracks:
            return
        fresh = None
        if self.tracks[-1].fresh:  # fresh tracks are the newest, at the end
            fresh = np.array([t.fresh for t in self.tracks])
        self._mean, self._cov = self.kf.predict(self._mean, self._cov, fresh)
        for t in self.tracks:
            t.age += 1
            t.time_since_update += 1
            t.fresh = False

    def step(self, dets: Detections) -> None:
        """Associate, update, create and delete tracks for already pre-processed ``dets``."""
        n = len(dets)
        xyah = dets.to_xyah()
        feats = dets.feature
        if n:
            sq = np.add.reduce(feats * feats, axis=1, keepdims=True)
            if not (sq.min() > 0 and sq.max() < np.inf):
                raise ValueError("features must be finite and non-zero")
            feats = feats / np.sqrt(sq)  # = normalize_rows(feats), bit for bit
        s_inv = self.kf.innovation_inverse(self._mean, self._cov) if n and self.tracks else None
        matches, unmatched_tracks, unmatched_dets = self._match(dets, xyah, feats, s_inv)
        tracks = self.tracks
        if matches:
            if len(matches) == len(tracks):  # every track matched: no gathers needed
                det_of = [0] * len(tracks)
                for t, d in matches:
                    det_of[t] = d
                self._mean, self._cov = self.kf.update(self._mean, self._cov, xyah[det_of], s_inv)
            else:
                ti = [t for t, _ in matches]
                di = [d for _, d in matches]
                self._mean[ti], self._cov[ti] = self.kf.update(
                    self._mean[ti], self._cov[ti], xyah[di], s_inv[ti]
                )
            cls = dets.class_id.tolist()
            n_init = self.config.n_init
            for t, d in matches:
                rec = tracks[t]
                rec.pending.append(feats[d])
                rec.vote(cls[d])
                rec.hits += 1
                rec.time_since_update = 0
                if rec.state == TrackState.TENTATIVE and rec.hits >= n_init:
                    rec.state = TrackState.CONFIRMED
        deleted = False
        for t in unmatched_tracks:
            rec = tracks[t]
            if rec.state == TrackState.TENTATIVE or rec.time_since_update > self.config.max_age:
                rec.state = TrackState.DELETED
                deleted = True
        if unmatched_dets:
            self._initiate(dets, xyah, feats, unmatched_dets)
        if deleted:
            alive = [t.state != TrackState.DELETED for t in self.tracks]
            self.tracks = [t for t, a in zip(self.tracks, alive, strict=True) if a]
            self._mean, self._cov = self._mean[alive], self._cov[alive]
        self._fit_metric()

    def outputs(self, camera: CameraModel | None = None) -> list[TrackOutput]:
        """This frame's output tracks (confirmed, missed at most this frame)."""
        rows = [
            i
            for i, t in enumerate(self.tracks)
            if t.state == TrackState.CONFIRMED and t.time_since_update <= 1
        ]
        if not rows:
            return []
        mean = self._mean[rows]
        tlwh = state_to_tlwh(mean)
        xyxy = np.concatenate([tlwh[:, :2], tlwh[:, :2] + tlwh[:, 2:]], axis=1)
        camera = camera if camera is not None else self.config.camera
        ground = None
        if camera is not None:
            ground = [
                None if g[0] != g[0] else (g[0], g[1])  # NaN: above the horizon
                for g in ground_positions(camera, xyxy).tolist()
            ]
        centres = mean[:, :2].tolist()
        boxes = xyxy.tolist()
        whs = tlwh.tolist()
        out = []
        for k, i in enumerate(rows):
            t = self.tracks[i]
            out.append(
                TrackOutput(
                    t.track_id,
                    tuple(boxes[k]),
                    t.class_id,
                    tuple(centres[k]),
                    t.age,
                    t.time_since_update,
                    "confirmed",
                    ground[k] if ground is not None else None,
                    tuple(whs[k]),
                )
            )
        return out

    def state_of(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """Kalman mean ``(8,)`` and covariance ``(8, 8)`` of ``tracks[index]`` (copies)."""
        return self._mean[index].copy(), self._cov[index].copy()

    # ------------------------------------------------------------------ internals
    def _match(
        self,
        dets: Detections,
        xyah: np.ndarray,
        feats: np.ndarray,
        s_inv: np.ndarray | None,
    ) -> tuple[list[la.Match], list[int], list[int]]:
        cfg = self.config
        tracks = self.tracks
        n = len(dets)
        confirmed = [i for i, t in enumerate(tracks) if t.state == TrackState.CONFIRMED]
        unconfirmed = [i for i, t in enumerate(tracks) if t.state != TrackState.CONFIRMED]
        threshold = cfg.max_cosine_distance
        if confirmed and n:
            if len(confirmed) == len(tracks):
                mean, sinv = self._mean, s_inv
            else:
                mean, sinv = self._mean[confirmed], s_inv[confirmed]
            gate = self.kf.gating_distance(mean, None, xyah, s_inv=sinv)
            inside = ~(gate > CHI2INV95[4])  # as the reference: NaN stays inside
            # Pairs outside the gate cost INFTY whatever their appearance: not computed.
            cost = self.metric.distance(feats, [tracks[i].track_id for i in confirmed], inside)
            lam = cfg.lambda_motion
            if lam > 0.0:
                ok = inside & (cost <= cfg.max_cosine_distance)
                cost = lam * gate + (1.0 - lam) * cost
                threshold = lam * CHI2INV95[4] + (1.0 - lam) * cfg.max_cosine_distance
            else:
                ok = inside
            cost[~ok] = la.INFTY_COST
        else:
            cost = np.zeros((len(confirmed), n))
        matches_a, unmatched_a, unmatched_dets = la.matching_cascade(
            cost,
            threshold,
            cfg.max_age,
            confirmed,
            [tracks[i].time_since_update for i in confirmed],
            range(n),
        )
        candidates = unconfirmed + [k for k in unmatched_a if tracks[k].time_since_update == 1]
        unmatched_a = [k for k in unmatched_a if tracks[k].time_since_update != 1]
        if candidates and unmatched_dets:
            iou = iou_cost(
                state_to_tlwh(self._mean[candidates]),
                [tracks[k].time_since_update for k in candidates],
                dets.tlwh[unmatched_dets],
            )
        else:
            iou = np.zeros((len(candidates), len(unmatched_dets)))
        matches_b, unmatched_b, unmatched_dets = la.min_cost_matching(
            iou, cfg.max_iou_distance, candidates, unmatched_dets
        )
        unmatched_tracks = list(set(unmatched_a + unmatched_b))
        return matches_a + matches_b, unmatched_tracks, unmatched_dets

    def _initiate(
        self, dets: Detections, xyah: np.ndarray, feats: np.ndarray, index: list[int]
    ) -> None:
        mean, cov = self.kf.initiate(xyah[index])
        self._mean = np.concatenate([self._mean, mean])
        self._cov = np.concatenate([self._cov, cov])
        cls = dets.class_id.tolist()
        for d in index:
            rec = TrackRecord(self._next_id, pending=[feats[d]])
            rec.vote(cls[d])
            self.tracks.append(rec)
            self._next_id += 1

    def _fit_metric(self) -> None:
        active, feats, ids = [], [], []
        for t in self.tracks:
            if t.state != TrackState.CONFIRMED:
                continue
            active.append(t.track_id)
            if t.pending:
                feats += t.pending
                ids += [t.track_id] * len(t.pending)
                t.pending = []
        self.metric.partial_fit(feats, ids, active)
