"""Nearest-neighbour cosine distance to per-track galleries (the reference's metric).

Each confirmed track keeps a gallery of its last ``budget`` L2-normalised descriptors; the
distance of a detection to a track is the smallest ``1 - cos`` over that gallery (the
paper's Eq. 6). All galleries live in one float32 buffer ``(slots, capacity, D)`` whose
unused rows are NaN, so one matrix product and one NaN-ignoring ``fmax`` give the distances
of every detection to every track at once.
"""

from __future__ import annotations

import numpy as np


def normalize_rows(x: np.ndarray) -> np.ndarray:
    """Rows divided by their L2 norm, in float32 (as the reference's cosine distance)."""
    x = np.asarray(x, dtype=np.float32)
    # What np.linalg.norm(x, axis=1, keepdims=True) computes for real input.
    return x / np.sqrt(np.add.reduce(x * x, axis=1, keepdims=True))


class GalleryMetric:
    """Galleries of normalised descriptors keyed by track id.

    Args:
        matching_threshold: cosine distances above this make a pair inadmissible.
        budget: most descriptors kept per track (the oldest go first); ``None`` keeps all.
    """

    def __init__(self, matching_threshold: float, budget: int | None = None) -> None:
        if budget is not None and budget < 1:
            raise ValueError(f"nn_budget must be >= 1 or None, got {budget}")
        self.matching_threshold = float(matching_threshold)
        self.budget = budget
        self._buf: np.ndarray | None = None  # (slots, capacity, D) float32, NaN = unused
        self._count: list[int] = []  # descriptors ever written per slot
        self._slot: dict[int, int] = {}  # track id -> slot
        self._free: list[int] = []
        self._high = 0  # slots in use are all < _high

    def __contains__(self, track_id: int) -> bool:
        return track_id in self._slot

    def samples(self, track_id: int) -> np.ndarray:
        """``(L, D)`` the gallery of one track (order not meaningful)."""
        slot = self._slot[track_id]
        rows = self._buf[slot]
        return rows[~np.isnan(rows[:, 0])]

    def _ensure(self, dim: int, need: int) -> None:
        if self._buf is None:
            cap = self.budget if self.budget is not None else max(8, need)
            self._buf = np.full((8, cap, dim), np.nan, dtype=np.float32)
            return
        if self._buf.shape[2] != dim:
            raise ValueError(f"feature dimension changed from {self._buf.shape[2]} to {dim}")
        if self.budget is None and need > self._buf.shape[1]:
            cap = max(need, 2 * self._buf.shape[1])
            grown = np.full((self._buf.shape[0], cap, dim), np.nan, dtype=np.float32)
            grown[:, : self._buf.shape[1]] = self._buf
            self._buf = grown

    def _new_slot(self) -> int:
        if self._free:
            self._free.sort()
            return self._free.pop(0)
        slot = self._high
        if slot >= self._buf.shape[0]:
            grown = np.full((2 * self._buf.shape[0],) + self._buf.shape[1:], np.nan, np.float32)
            grown[: self._buf.shape[0]] = self._buf
            self._buf = grown
        self._high += 1
        self._count.append(0)
        return slot

    def _place(self, track_ids: list[int], dim: int) -> tuple[list[int], list[int]]:
        """Slot and row of each new descriptor (in order; new galleries as needed)."""
        slot_of, count, budget = self._slot, self._count, self.budget
        slots, heads = [], []
        for track_id in track_ids:
            slot = slot_of.get(track_id)
            if slot is None:
                slot = self._new_slot()
                count[slot] = 0
                slot_of[track_id] = slot
            k = count[slot]
            count[slot] = k + 1
            if budget is None:
                self._ensure(dim, k + 1)
                heads.append(k)
            else:
                heads.append(k % budget)
            slots.append(slot)
        return slots, heads

    def partial_fit(
        self, features: list[np.ndarray] | np.ndarray, track_ids: list[int], active: list[int]
    ) -> None:
        """Add normalised descriptors ``features[i]`` (D,) to ``track_ids[i]``'s gallery, in
        order, then drop every gallery whose track id is not in ``active``. ``features`` is
        a list of ``(D,)`` arrays or one ``(K, D)`` array."""
        if len(features):
            dim = len(features[0])
            if self._buf is None:
                self._ensure(dim, 1)
            slots = [self._slot.get(t, -1) for t in track_ids]
            if self.budget is not None and -1 not in slots and len(set(slots)) == len(slots):
                # The usual frame: one descriptor each for tracks that have a gallery.
                count, budget = self._count, self.budget
                heads = [count[s] % budget for s in slots]
                for s in slots:
                    count[s] += 1
            else:
                slots, heads = self._place(track_ids, dim)
            self._ensure(dim, 0)
            self._buf[np.array(slots), np.array(heads)] = np.asarray(features, np.float32)
        keep = set(active)
        if self._slot.keys() != keep:
            for track_id in [t for t in self._slot if t not in keep]:
                slot = self._slot.pop(track_id)
                self._buf[slot] = np.nan
                self._count[slot] = 0
                self._free.append(slot)
            while self._high > 0 and self._high - 1 in self._free:
                self._high -= 1
                self._free.remove(self._high)
                self._count.pop()

    def distance(
        self,
        features: np.ndarray,
        track_ids: list[int],
        mask: np.ndarray | None = None,
        fill: float = np.inf,
    ) -> np.ndarray:
        """Smallest cosine distance of each detection to each listed track.

        Args:
            features: ``(N, D)`` float32 normalised detection descriptors.
            track_ids: ``T`` ids, each with a gallery.
            mask: optional ``(T, N)`` bool, the pairs wanted (e.g. those inside the motion
                gate); the others are not computed and come back as ``fill``.
            fill: the value of the pairs not wanted (default ``inf``).

        Returns:
            ``(T, N)`` float64 distances in [0, 2].
        """
        n = len(features)
        if not track_ids or n == 0:
            return np.zeros((len(track_ids), n))
        slot = self._slot
        rows = [slot[t] for t in track_ids]
        buf = self._buf[: self._high]
        if mask is None:
            s, cap, dim = buf.shape
            sims = np.dot(buf.reshape(s * cap, dim), np.ascontiguousarray(features.T))
            # min over the gallery of 1 - cos == 1 - max cos (1 - x is monotone, and so is
            # its rounding); NaN rows (unused) are ignored by fmax.
            best = np.fmax.reduce(sims.T.reshape(n, s, cap), axis=2)
            return (1.0 - best.T[rows]).astype(np.float64)
        # Only the wanted pairs: per track its k first wanted detections, one batched
        # product (tracks, capacity, D) @ (tracks, D, k) over the galleries in place.
        t = len(rows)
        per_row = np.add.reduce(mask, axis=1)  # wanted pairs per track
        k = int(np.maximum.reduce(per_row))  # 1: no row wants two (the usual case)
        if k == 0:
            return np.full((t, n), fill)
        if k == 1:  # the first wanted detection of each row (0 where none: padding)
            order = mask.argmax(axis=1)[:, None]
        else:  # (T, k) detection indices, wanted ones first, in order
            order = (~mask).argsort(axis=1, kind="stable")[:, :k]
        if len(buf) == t and rows == list(range(t)):
            picked = features[order]  # slots are the listed tracks, in order
            sims = np.matmul(buf, picked.transpose(0, 2, 1))  # (T, capacity, k)
            best = 1.0 - np.fmax.reduce(sims, axis=1)  # (T, k)
        else:  # galleries stay in place; slots not listed multiply zeros
            picked = np.zeros((len(buf), k, features.shape[1]), dtype=np.float32)
            picked[rows] = features[order]
            sims = np.matmul(buf, picked.transpose(0, 2, 1))  # (slots, capacity, k)
            best = 1.0 - np.fmax.reduce(sims, axis=1)[rows]
        if k == 1:  # at most one wanted pair per row, at ``order``: broadcast it there
            out = np.empty((t, n))
            out.fill(fill)
            np.copyto(out, best, where=mask)
            return out
        out = np.full((t, n), fill)
        # Padding columns of ``order`` point at unwanted detections: they get ``fill``.
        valid = np.arange(k) < per_row[:, None]
        out[np.arange(t)[:, None], order] = np.where(valid, best, np.float64(fill))
        return out
