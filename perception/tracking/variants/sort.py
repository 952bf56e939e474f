"""SORT (Bewley et al. 2016, "Simple Online and Realtime Tracking"): the no-appearance
baseline — a constant-velocity Kalman filter per track and one IoU assignment per frame.

It follows the ``trackers`` package's clean-room SORT (roboflow, 2.6), the peer it is
checked against (``tests/perception/tracking/test_tracking_peers.py``): on the same
detections both give the same identities on the same boxes. Shared with that peer, and
where both depart from the paper:

- the Kalman state is the box corners and their velocities (``box_kalman``), not the
  paper's centre, area and aspect ratio;
- a track gets its id when it is confirmed (``n_init`` matches in all), not at creation,
  so ids count confirmed tracks only; ids start at 1 here (0 in the peer);
- a track lives ``max_age`` frames without a match once confirmed; an unconfirmed one
  dies at its first miss;
- only detections matched this frame to a confirmed track are output, with the
  detection's box (the paper outputs the Kalman estimate).

Departures from the peer: ``min_confidence`` drops detections before anything else (the
peer keeps them all; set it to 0 for the peer's behaviour); ``new_track_confidence`` is the
peer's ``track_activation_threshold``; the class is the majority over the track's
detections; optional ego-motion compensation (:meth:`apply_ego_motion`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from scipy.optimize import linear_sum_assignment

from perception.boxes import iou_xyxy
from perception.mot_io import xyxy_to_xywh
from perception.settings.groups import check_tracker_fields
from perception.tracking.config import pin_blas
from perception.tracking.ego_motion import check_transform, warp_xyxy_states
from perception.tracking.ground_projection import CameraModel, ground_positions
from perception.tracking.track import TrackOutput
from perception.tracking.variants import box_kalman

__all__ = ["SortConfig", "SortTracker"]


@dataclass
class SortConfig:
    """Parameters of :class:`SortTracker` (defaults: the peer's, but ``n_init``).

    Attributes:
        min_confidence: detections scoring below are dropped first (0 = keep all).
        new_track_confidence: an unmatched detection starts a track from this score.
        max_iou_distance: a match needs IoU >= ``1 - max_iou_distance`` (peer: 0.3).
        max_age: frames a confirmed track survives without a match.
        n_init: matches (the first detection included) to confirm a track.
        blas_threads: BLAS pool limit, once per process (as deep SORT's).
    """

    min_confidence: float = 0.0
    new_track_confidence: float = 0.25
    max_iou_distance: float = 0.7
    max_age: int = 30
    n_init: int = 3
    blas_threads: int | None = 1

    KIND: ClassVar[str] = "sort"

    def __post_init__(self) -> None:
        check_tracker_fields(self, self.KIND)  # ranges: the schema's tracker group


class _Track:
    """Bookkeeping of one track (its Kalman state is a row of the tracker's arrays)."""

    __slots__ = ("track_id", "hits", "streak", "since", "age", "votes", "class_id")

    def __init__(self, class_id: int) -> None:
        self.track_id = -1  # given at confirmation
        self.hits = 1  # matches so far, the first detection included
        self.streak = 1  # consecutive matches (ByteTrack's maturity)
        self.since = 0  # frames since the last match
        self.age = 0
        self.votes = {class_id: 1}
        self.class_id = class_id

    def vote(self, class_id: int) -> None:
        n = self.votes[class_id] = self.votes.get(class_id, 0) + 1
        best = self.votes[self.class_id]
        if class_id != self.class_id and (n > best or (n == best and class_id < self.class_id)):
            self.class_id = class_id


def assign(similarity: np.ndarray, min_similarity: float
           ) -> tuple[list[tuple[int, int]], list[int], list[int]]:
    """Maximum-similarity assignment keeping pairs ``>= min_similarity``: matches in row
    order, then the sorted unmatched rows and columns (the peer's rule)."""
    n_rows, n_cols = similarity.shape
    matches: list[tuple[int, int]] = []
    if n_rows and n_cols:
        rows, cols = linear_sum_assignment(similarity, maximize=True)
        ok = similarity[rows, cols] >= min_similarity
        matches = list(zip(rows[ok].tolist(), cols[ok].tolist(), strict=True))
    used_r = {r for r, _ in matches}
    used_c = {c for _, c in matches}
    return (matches, [r for r in range(n_rows) if r not in used_r],
            [c for c in range(n_cols) if c not in used_c])


class SortTracker:
    """SORT with the tracker interface of :class:`perception.tracking.Tracker`.

    Args:
        config: parameters (defaults: :class:`SortConfig`).
    """

    def __init__(self, config: SortConfig | None = None) -> None:
        self.config = config if config is not None else SortConfig()
        pin_blas(self.config.blas_threads)
        self.tracks: list[_Track] = []
        self._mean = np.zeros((0, 8))
        self._cov = np.zeros((0, 3))
        self._next_id = 1

    # ------------------------------------------------------------------ public API
    def update(self, boxes: np.ndarray, scores: np.ndarray, classes: np.ndarray,
               features: np.ndarray | None = None, camera: CameraModel | None = None
               ) -> list[TrackOutput]:
        """One frame. ``boxes (N, 4)`` x1, y1, x2, y2 px, ``scores (N,)``, ``classes (N,)``;
        ``features`` are ignored (no appearance). Returns the confirmed tracks matched
        this frame, in detection order, each with its detection's box."""
        boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
        scores = np.asarray(scores, dtype=np.float64).reshape(-1)
        classes = np.asarray(classes).reshape(-1)
        if not len(scores) == len(classes) == len(boxes):
            raise ValueError(f"expected boxes (N, 4), scores (N,), classes (N,); got "
                             f"{boxes.shape}, {scores.shape}, {classes.shape}")
        if self.config.min_confidence > 0:
            keep = scores >= self.config.min_confidence
            boxes, scores, classes = boxes[keep], scores[keep], classes[keep]
        if not self.tracks and not len(boxes):
            return []
        self._predict()
        matches, spawn = self._associate(self._mean[:, :4], boxes, scores)
        cls = classes.astype(np.int64).tolist()
        out_rows: list[tuple[int, _Track]] = []
        if matches:
            ti = np.array([t for t, _ in matches], dtype=np.intp)
            di = np.array([d for _, d in matches], dtype=np.intp)
            self._mean[ti], self._cov[ti] = box_kalman.update(
                self._mean[ti], self._cov[ti], boxes[di])
            for t, d in matches:
                rec = self.tracks[t]
                rec.hits += 1
                rec.streak += 1
                rec.since = 0
                rec.vote(cls[d])
                if self._ready(rec):
                    if rec.track_id < 0:
                        rec.track_id = self._next_id
                        self._next_id += 1
                    out_rows.append((d, rec))
        if spawn:
            mean, cov = box_kalman.initiate(boxes[np.array(spawn, dtype=np.intp)])
            self._mean = np.concatenate([self._mean, mean])
            self._cov = np.concatenate([self._cov, cov])
            self.tracks += [_Track(cls[d]) for d in spawn]
        self._prune()
        return self._outputs(sorted(out_rows, key=lambda r: r[0]), boxes, camera)

    def update_tlwh(self, tlwh: np.ndarray, scores: np.ndarray, classes: np.ndarray,
                    features: np.ndarray | None = None, camera: CameraModel | None = None
                    ) -> list[TrackOutput]:
        """As :meth:`update` with boxes ``(N, 4)`` top-left x, y, width, height (px)."""
        tlwh = np.asarray(tlwh, dtype=np.float64).reshape(-1, 4)
        return self.update(np.c_[tlwh[:, :2], tlwh[:, :2] + tlwh[:, 2:]], scores, classes,
                           features, camera)

    def apply_ego_motion(self, transform: np.ndarray) -> None:
        """Move every track's state through the ``(3, 3)`` image transform from the last
        frame to the next (call before that frame's :meth:`update`)."""
        self._mean = warp_xyxy_states(self._mean, check_transform(transform))

    # ------------------------------------------------------------------ internals
    def _ready(self, rec: _Track) -> bool:
        """A matched track is confirmed (gets its id, is output): ``n_init`` hits in all."""
        return rec.hits >= self.config.n_init

    def _mature(self, rec: _Track) -> bool:
        """Survives a miss (as the peer's SORT: cumulative hits)."""
        return rec.hits >= self.config.n_init

    def _predict(self) -> None:
        if self.tracks:
            self._mean, self._cov = box_kalman.predict(self._mean, self._cov)
        for rec in self.tracks:
            rec.since += 1
            rec.age += 1

    def _associate(self, predicted: np.ndarray, boxes: np.ndarray, scores: np.ndarray
                   ) -> tuple[list[tuple[int, int]], list[int]]:
        """``(track, detection)`` matches in id-allocation order; detections to spawn."""
        iou = iou_xyxy(predicted, boxes)
        matches, _, unmatched = assign(iou, 1.0 - self.config.max_iou_distance)
        thr = self.config.new_track_confidence
        return matches, [d for d in unmatched if scores[d] >= thr]

    def _prune(self) -> None:
        max_age = self.config.max_age
        alive = [r.since <= max_age and (r.since == 0 or self._mature(r)) for r in self.tracks]
        if not all(alive):
            self.tracks = [r for r, a in zip(self.tracks, alive, strict=True) if a]
            self._mean, self._cov = self._mean[alive], self._cov[alive]

    @staticmethod
    def _outputs(rows: list[tuple[int, _Track]], boxes: np.ndarray,
                 camera: CameraModel | None) -> list[TrackOutput]:
        if not rows:
            return []
        picked = boxes[[d for d, _ in rows]]
        ground: list = [None] * len(rows)
        if camera is not None:
            ground = [None if g[0] != g[0] else (g[0], g[1])
                      for g in ground_positions(camera, picked).tolist()]
        tlwh = xyxy_to_xywh(picked).tolist()
        out = []
        for (_, rec), (x1, y1, x2, y2), g, tl in zip(rows, picked.tolist(), ground, tlwh,
                                                    strict=True):
            out.append(TrackOutput(rec.track_id, (x1, y1, x2, y2), rec.class_id,
                                   ((x1 + x2) / 2, (y1 + y2) / 2), rec.age, 0, "confirmed",
                                   g, tuple(tl)))
        return out
