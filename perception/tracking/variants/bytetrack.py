"""ByteTrack (Zhang et al. 2022, "ByteTrack: Multi-Object Tracking by Associating Every
Detection Box"): SORT plus a second association that gives the tracks left unmatched by
the high-score boxes a chance at the low-score ones, so an occluded target whose score
drops keeps its identity instead of being replaced.

It follows the ``trackers`` package's clean-room ByteTrack (roboflow, 2.6), the peer it
is checked against; on the same detections both give the same identities on the same
boxes. Shared with that peer, and where both depart from the paper: the corner-form
Kalman filter of :mod:`box_kalman` (the paper uses deep SORT's ``x, y, a, h`` filter with
its height-scaled noises); one pool of tracks in both stages (the paper matches
unconfirmed tracks separately, and activates new tracks on the first frame); a track is
confirmed after ``n_init`` consecutive matches (a miss resets the count until then) and
gets its id then; only matched detections of confirmed tracks are output, with the
detection's box.

Departures from the peer: ``min_confidence`` drops detections below it first (the paper's
low threshold, 0.1; the peer keeps every box: set 0 for its behaviour); the class is the
majority over the track's detections; optional ego-motion compensation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from perception.boxes import iou_xyxy
from perception.tracking.variants.sort import SortConfig, SortTracker, _Track, assign

__all__ = ["ByteTrackConfig", "ByteTracker"]


@dataclass
class ByteTrackConfig(SortConfig):
    """:class:`SortConfig` plus the score split (defaults: the peer's thresholds).

    Attributes:
        high_confidence: boxes scoring at least this take part in the first association
            (and may start tracks); the others only in the second.
        new_track_confidence: an unmatched high box starts a track from this score.
    """

    high_confidence: float = 0.6
    new_track_confidence: float = 0.7

    KIND: ClassVar[str] = "bytetrack"


class ByteTracker(SortTracker):
    """ByteTrack with the tracker interface of :class:`perception.tracking.Tracker`."""

    def __init__(self, config: ByteTrackConfig | None = None) -> None:
        super().__init__(config if config is not None else ByteTrackConfig())

    def _ready(self, rec: _Track) -> bool:
        """Confirmed once for good: ``n_init`` consecutive matches at some point."""
        return rec.track_id >= 0 or rec.streak >= self.config.n_init

    _mature = _ready

    def _predict(self) -> None:
        for rec in self.tracks:
            if rec.since > 0:  # missed last frame: the streak starts again
                rec.streak = 0
        super()._predict()

    def _associate(self, predicted: np.ndarray, boxes: np.ndarray, scores: np.ndarray
                   ) -> tuple[list[tuple[int, int]], list[int]]:
        cfg = self.config
        high = np.flatnonzero(scores >= cfg.high_confidence)
        low = np.flatnonzero(scores < cfg.high_confidence)
        min_iou = 1.0 - cfg.max_iou_distance
        first, rest, unmatched_high = assign(
            iou_xyxy(predicted, boxes[high]), min_iou)
        matches = [(t, int(high[d])) for t, d in first]
        if rest and len(low):
            second, _, _ = assign(iou_xyxy(predicted[rest], boxes[low]), min_iou)
            matches += [(rest[t], int(low[d])) for t, d in second]
        thr = cfg.new_track_confidence
        spawn = [int(high[d]) for d in unmatched_high if scores[high[d]] >= thr]
        return matches, spawn
