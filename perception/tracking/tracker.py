"""The deep SORT multi-target tracker (Wojke et al. 2017), batched over tracks.

Per frame, as the reference ``Tracker.predict`` + ``Tracker.update``: Kalman prediction;
a matching cascade of confirmed tracks against detections by appearance (gated by the
Mahalanobis distance), most recently updated tracks first; IoU matching of tentative
tracks and of confirmed ones missed only last frame; Kalman updates, misses, new tentative
tracks for unmatched detections (IDs from 1, in detection order), deletion; and gallery
updates. Results equal the reference's; only the arithmetic is stacked so that one numpy
call serves all tracks (and a frame costs a few dozen such calls, not one per track).
"""

from __future__ import annotations

import numpy as np

from perception.mot_io import xyxy_to_xywh
from perception.tracking import linear_assignment as la
from perception.tracking.config import TrackerConfig, pin_blas
from perception.tracking.detection import Detections
from perception.tracking.ego_motion import check_transform, warp_xyah_states
from perception.tracking.ground_projection import CameraModel
from perception.tracking.iou_matching import iou_cost
from perception.tracking.kalman_blocks import BlockKalmanFilter, blocks_to_full
from perception.tracking.kalman_filter import CHI2INV95
from perception.tracking.nn_matching import GalleryMetric
from perception.tracking.outputs import frame_outputs, state_to_tlwh
from perception.tracking.preprocessing import select_detections
from perception.tracking.track import TrackOutput, TrackRecord, TrackState

__all__ = ["Tracker", "state_to_tlwh"]

_CONFIRMED, _TENTATIVE, _DELETED = TrackState.CONFIRMED, TrackState.TENTATIVE, TrackState.DELETED
_GATE = CHI2INV95[4]


class Tracker:
    """deep SORT with the reference application's pre-processing.

    Args:
        config: parameters (defaults: the reference application's).

    Attributes:
        tracks: live tracks, oldest first (the reference's order).
    """

    def __init__(self, config: TrackerConfig | None = None) -> None:
        self.config = config if config is not None else TrackerConfig()
        pin_blas(self.config.blas_threads)
        self.kf = BlockKalmanFilter()  # = KalmanFilter, bit for bit, on 2×2 blocks
        self.metric = GalleryMetric(self.config.max_cosine_distance, self.config.nn_budget)
        self.tracks: list[TrackRecord] = []
        self._mean = np.zeros((0, 8))
        self._cov = np.zeros((0, 4, 4))  # covariance blocks (see kalman_blocks)
        self._next_id = 1
        self._scores = np.zeros(0)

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
        return self.update_tlwh(xyxy_to_xywh(boxes), scores, classes, features, camera)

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
        keep = select_detections(
            tlwh, scores, cfg.min_confidence, cfg.nms_max_overlap, cfg.min_detection_height
        )
        self._scores = scores[keep]  # (variants read them, e.g. StrongSORT's NSA update)
        self.predict()
        classes = classes[keep]
        if classes.dtype != np.int64:
            classes = classes.astype(np.int64)
        self._step(tlwh[keep].astype(np.float32), classes.tolist(), features[keep])
        return self.outputs(camera)

    def predict(self) -> None:
        """Propagate every track one frame (call once per frame, before :meth:`step`)."""
        tracks = self.tracks
        if not tracks:
            return
        fresh = None
        if tracks[-1].fresh:  # fresh tracks are the newest, at the end
            fresh = np.array([t.fresh for t in tracks])
            for t in tracks:
                t.fresh = False
        self._mean, self._cov = self.kf.predict(self._mean, self._cov, fresh)
        for t in tracks:
            t.age += 1
            t.time_since_update += 1

    def step(self, dets: Detections) -> None:
        """Associate, update, create and delete tracks for already pre-processed ``dets``."""
        self._step(dets.tlwh, dets.class_id.tolist(), dets.feature)

    def outputs(self, camera: CameraModel | None = None) -> list[TrackOutput]:
        """This frame's output tracks (confirmed, missed at most this frame)."""
        camera = camera if camera is not None else self.config.camera
        return frame_outputs(self.tracks, self._mean, camera)

    def apply_ego_motion(self, transform: np.ndarray) -> None:
        """Move every track's state through the ``(3, 3)`` image transform from the last
        frame to the next (call before that frame's :meth:`update`; see ``ego_motion``)."""
        self._mean = warp_xyah_states(self._mean, check_transform(transform))

    def state_of(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """Kalman mean ``(8,)`` and covariance ``(8, 8)`` of ``tracks[index]`` (copies)."""
        return self._mean[index].copy(), blocks_to_full(self._cov[index : index + 1])[0]

    # ------------------------------------------------------------------ internals
    def _step(self, tlwh: np.ndarray, cls: list[int], feats: np.ndarray) -> None:
        """:meth:`step` on ``(N, 4)`` float32 boxes, class ids and raw descriptors."""
        n = len(tlwh)
        xyah = Detections.xyah_of(tlwh)
        if n:
            sq = np.add.reduce(feats * feats, axis=1, keepdims=True)
            lo, hi = np.minimum.reduce(sq, axis=None), np.maximum.reduce(sq, axis=None)
            if not (lo > 0 and hi < np.inf):
                raise ValueError("features must be finite and non-zero")
            feats = feats / np.sqrt(sq)  # = normalize_rows(feats), bit for bit
        tracks = self.tracks
        s_inv = self.kf.innovation_inverse(self._mean, self._cov) if n and tracks else None
        matches, unmatched_tracks, unmatched_dets = self._match(tlwh, xyah, feats, s_inv)
        direct: dict[int, int] = {}  # track id -> row of its new descriptor (see _fit_metric)
        if matches:
            self._kalman_update(matches, xyah, s_inv)
            n_init = self.config.n_init
            for t, d in matches:
                rec = tracks[t]
                c = cls[d]
                if c == rec.class_id and c >= 0:  # the usual vote: the majority grows
                    rec.class_votes[c] += 1
                else:
                    rec.vote(c)
                rec.hits += 1
                rec.time_since_update = 0
                if rec.state == _CONFIRMED:
                    direct[rec.track_id] = d
                else:  # tentative (live tracks are never deleted)
                    rec.pending.append(feats[d])
                    if rec.hits >= n_init:
                        rec.state = _CONFIRMED
        deleted = False
        max_age = self.config.max_age
        for t in unmatched_tracks:
            rec = tracks[t]
            if rec.state == _TENTATIVE or rec.time_since_update > max_age:
                rec.state = _DELETED
                deleted = True
        if unmatched_dets:
            self._initiate(cls, xyah, feats, unmatched_dets)
        if deleted:
            alive = [t.state != _DELETED for t in self.tracks]
            self.tracks = [t for t, a in zip(self.tracks, alive, strict=True) if a]
            self._mean, self._cov = self._mean[alive], self._cov[alive]
        self._fit_metric(feats, direct)

    def _kalman_update(self, matches: list[la.Match], xyah: np.ndarray, s_inv: np.ndarray) -> None:
        if len(matches) == len(self.tracks):  # every track matched: no gathers of state
            z = xyah.take([d for _, d in sorted(matches)], axis=0)
            self._mean, self._cov = self.kf.update(self._mean, self._cov, z, s_inv)
            return
        ti = np.array([t for t, _ in matches], dtype=np.intp)
        di = np.array([d for _, d in matches], dtype=np.intp)
        self._mean[ti], self._cov[ti] = self.kf.update(
            self._mean[ti], self._cov[ti], xyah[di], s_inv[ti]
        )

    def _match(
        self,
        tlwh: np.ndarray,
        xyah: np.ndarray,
        feats: np.ndarray,
        s_inv: np.ndarray | None,
    ) -> tuple[list[la.Match], list[int], list[int]]:
        cfg = self.config
        tracks = self.tracks
        n = len(tlwh)
        confirmed = [i for i, t in enumerate(tracks) if t.state == _CONFIRMED]
        if len(confirmed) == len(tracks):
            unconfirmed, listed = [], tracks
        else:
            unconfirmed = [i for i, t in enumerate(tracks) if t.state != _CONFIRMED]
            listed = [tracks[i] for i in confirmed]
        since = [t.time_since_update for t in listed]
        ids = [t.track_id for t in listed]
        threshold = cfg.max_cosine_distance
        if confirmed and n:
            if len(confirmed) == len(tracks):
                mean, sinv = self._mean, s_inv
            else:
                rows = np.array(confirmed, dtype=np.intp)
                mean, sinv = self._mean[rows], s_inv[rows]
            gate = self.kf.gating_distance(mean, sinv, xyah)
            inside = ~(gate > _GATE)  # as the reference: NaN stays inside
            # Pairs outside the gate cost INFTY whatever their appearance: not computed.
            lam = cfg.lambda_motion
            if lam > 0.0:
                cost = self.metric.distance(feats, ids, inside)
                ok = inside & (cost <= cfg.max_cosine_distance)
                cost = lam * gate + (1.0 - lam) * cost
                threshold = lam * _GATE + (1.0 - lam) * cfg.max_cosine_distance
                cost[~ok] = la.INFTY_COST
            else:
                cost = self.metric.distance(feats, ids, inside, fill=la.INFTY_COST)
        else:
            cost = np.zeros((len(confirmed), n))
        matches_a, unmatched_a, unmatched_dets = self._first_stage(
            cost, threshold, confirmed, since, n
        )
        candidates = unconfirmed + [k for k in unmatched_a if tracks[k].time_since_update == 1]
        if not candidates:
            return matches_a, unmatched_a, unmatched_dets
        unmatched_a = [k for k in unmatched_a if tracks[k].time_since_update != 1]
        if unmatched_dets:
            rows = np.array(candidates, dtype=np.intp)
            iou = iou_cost(
                state_to_tlwh(self._mean[rows]),
                [tracks[k].time_since_update for k in candidates],
                tlwh[np.array(unmatched_dets, dtype=np.intp)],
            )
        else:
            iou = np.zeros((len(candidates), 0))
        matches_b, unmatched_b, unmatched_dets = la.min_cost_matching(
            iou, cfg.max_iou_distance, candidates, unmatched_dets
        )
        unmatched_tracks = list(set(unmatched_a + unmatched_b))
        return matches_a + matches_b, unmatched_tracks, unmatched_dets

    def _first_stage(
        self, cost: np.ndarray, threshold: float, confirmed: list[int], since: list[int], n: int
    ) -> tuple[list[la.Match], list[int], list[int]]:
        """Confirmed tracks × detections by ``cost``: the reference's matching cascade."""
        return la.matching_cascade(cost, threshold, self.config.max_age, confirmed, since, range(n))

    def _initiate(
        self, cls: list[int], xyah: np.ndarray, feats: np.ndarray, index: list[int]
    ) -> None:
        mean, cov = self.kf.initiate(xyah[np.array(index, dtype=np.intp)])
        self._mean = np.concatenate([self._mean, mean])
        self._cov = np.concatenate([self._cov, cov])
        for d in index:
            rec = TrackRecord(self._next_id, pending=[feats[d]])
            rec.vote(cls[d])
            self.tracks.append(rec)
            self._next_id += 1

    def _fit_metric(self, feats: np.ndarray, direct: dict[int, int]) -> None:
        """Move this frame's descriptors of confirmed tracks into their galleries.

        ``direct`` maps the id of a track confirmed before this frame and matched in it to
        the row of its new descriptor in ``feats`` (such a track has nothing pending);
        other confirmed tracks bring their ``pending`` list. Order: the tracks' order.
        """
        confirmed = [t for t in self.tracks if t.state == _CONFIRMED]
        active = [t.track_id for t in confirmed]
        rows = [direct.get(tid) for tid in active]
        if None not in rows:  # all confirmed before and matched: one gather, track order
            self.metric.partial_fit(feats.take(rows, axis=0) if rows else [], active, active)
            return
        ids: list[int] = []
        new: list[np.ndarray] = []
        for t, d in zip(confirmed, rows, strict=True):
            if d is not None:
                new.append(feats[d])
                ids.append(t.track_id)
            elif t.pending:
                new += t.pending
                ids += [t.track_id] * len(t.pending)
                t.pending = []
        self.metric.partial_fit(new, ids, active)
