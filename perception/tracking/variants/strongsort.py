"""StrongSORT's upgrades of deep SORT (Du et al. 2023, "StrongSORT: Make DeepSORT Great
Again"), each switchable so that each is measured on its own:

- ``ema_alpha`` (EMA): one exponential moving average of the descriptors per track
  (:class:`~perception.tracking.variants.ema_gallery.EmaGallery`, α = 0.9) instead of the gallery;
  0 keeps deep SORT's gallery;
- ``nsa`` (NSA Kalman): the measurement noise of each update is scaled by ``1 − score``
  of its detection, so confident boxes pull the state harder;
- ``lambda_motion`` (appearance and motion together): cost ``λ d_Mahalanobis + (1 − λ)
  d_cosine`` with λ = 0.02 (StrongSORT's 0.98 appearance weight);
- ``cascade`` = False (vanilla matching): one assignment over all confirmed tracks
  instead of the matching cascade by age.

Departures from the paper: the descriptor is this project's (not BoT's ResNet-50); ECC
camera-motion compensation is replaced by the machine's own ego-motion
(:meth:`apply_ego_motion`, ``tracker.ego_motion``); the cost keeps both gates of deep SORT
(Mahalanobis χ²(0.95) and ``max_cosine_distance``) and thresholds the fused cost at the
same fusion of the two thresholds; the offline AFLink and GSI steps do not apply online.
With every upgrade off the tracker is deep SORT, bit for bit (tested).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from perception.tracking import linear_assignment as la
from perception.tracking.config import TrackerConfig
from perception.tracking.kalman_filter import _R_CONST, _R_STD
from perception.tracking.tracker import Tracker
from perception.tracking.variants.ema_gallery import EmaGallery

__all__ = ["StrongSortConfig", "StrongSortTracker"]


@dataclass
class StrongSortConfig(TrackerConfig):
    """:class:`TrackerConfig` plus the upgrades (defaults: all on).

    Attributes:
        ema_alpha: EMA weight of the old average (0 = deep SORT's gallery).
        nsa: scale each update's measurement noise by ``1 - score``.
        cascade: keep deep SORT's matching cascade (False: one global assignment).
    """

    lambda_motion: float = 0.02
    ema_alpha: float = 0.9
    nsa: bool = True
    cascade: bool = False

    KIND: ClassVar[str] = "strongsort"


class StrongSortTracker(Tracker):
    """deep SORT with StrongSORT's upgrades (see the module docstring)."""

    def __init__(self, config: StrongSortConfig | None = None) -> None:
        super().__init__(config if config is not None else StrongSortConfig())
        if self.config.ema_alpha > 0:
            self.metric = EmaGallery(self.config.ema_alpha)

    def _first_stage(self, cost, threshold, confirmed, since, n):
        if self.config.cascade:
            return super()._first_stage(cost, threshold, confirmed, since, n)
        return la.min_cost_matching(cost, threshold, confirmed, list(range(n)))

    def _kalman_update(self, matches, xyah, s_inv):
        scores = self._scores
        if self.config.nsa and len(scores) == len(xyah):
            s_inv = s_inv.copy()
            ti = np.array([t for t, _ in matches], dtype=np.intp)
            di = np.array([d for _, d in matches], dtype=np.intp)
            r = np.square(self._mean[ti, 3:4] * _R_STD) + _R_CONST
            conf = np.clip(scores[di], 0.0, 1.0)[:, None]
            s_inv[ti] = 1.0 / (self._cov[ti, 0] + (1.0 - conf) * r)
        super()._kalman_update(matches, xyah, s_inv)
