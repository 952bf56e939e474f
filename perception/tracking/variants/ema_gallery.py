"""StrongSORT's appearance state: one exponential moving average of each track's
descriptors (its "EMA bank") instead of deep SORT's gallery of the last ``nn_budget``.

``e ← α e + (1 − α) f`` then ``e ← e / ‖e‖``, for each new normalised descriptor ``f`` in
order (a track's first descriptor sets ``e``); the distance of a detection to a track is
``1 − e · f``. The interface is :class:`perception.tracking.nn_matching.GalleryMetric`'s
(``partial_fit``, ``distance``), so the tracker takes either.
"""

from __future__ import annotations

import numpy as np

__all__ = ["EmaGallery"]


class EmaGallery:
    """Per-track EMA descriptors.

    Args:
        alpha: weight of the old average, in [0, 1) (StrongSORT: 0.9).
    """

    def __init__(self, alpha: float = 0.9) -> None:
        if not 0.0 <= alpha < 1.0:
            raise ValueError(f"ema_alpha must be in [0, 1), got {alpha}")
        self.alpha = alpha
        self._bank: dict[int, np.ndarray] = {}

    def __contains__(self, track_id: int) -> bool:
        return track_id in self._bank

    def samples(self, track_id: int) -> np.ndarray:
        """``(1, D)``: the track's average (as a one-row gallery)."""
        return self._bank[track_id][None, :]

    def partial_fit(self, features, track_ids: list[int], active: list[int]) -> None:
        """Fold ``features[i]`` (D,) into ``track_ids[i]``'s average, in order; forget the
        tracks not in ``active``."""
        a, bank = self.alpha, self._bank
        for f, tid in zip(features, track_ids, strict=True):
            old = bank.get(tid)
            e = np.asarray(f, np.float32) if old is None else a * old + (1.0 - a) * f
            bank[tid] = (e / np.linalg.norm(e)).astype(np.float32)
        if bank.keys() != set(active):
            keep = set(active)
            for tid in [t for t in bank if t not in keep]:
                del bank[tid]

    def distance(self, features: np.ndarray, track_ids: list[int],
                 mask: np.ndarray | None = None, fill: float = np.inf) -> np.ndarray:
        """``(T, N)`` cosine distances of ``(N, D)`` normalised descriptors to the listed
        tracks' averages; pairs outside ``mask`` (``(T, N)`` bool) are ``fill``."""
        n = len(features)
        if not track_ids or n == 0:
            return np.zeros((len(track_ids), n))
        bank = np.stack([self._bank[t] for t in track_ids])
        out = (1.0 - bank @ features.T).astype(np.float64)
        if mask is not None:
            out[~mask] = fill
        return out
