"""The deep SORT Kalman filter on its 2×2 blocks: the same numbers, a few calls per frame.

Why this works: the reference's covariances never couple two box coordinates. The initial
covariance and the noises Q and R are diagonal, and the motion matrix F only couples a
coordinate with its own velocity, so every covariance ``P`` (8, 8) is zero except at
``(i, i)``, ``(i, i + 4)``, ``(i + 4, i)`` and ``(i + 4, i + 4)`` for ``i`` in 0..3, and the
innovation covariance ``S = H P Hᵀ + R`` (4, 4) is diagonal. Storing those four entries per
coordinate replaces 8×8 matrix products by element-wise arithmetic.

Bit for bit: every value below is computed with the same operations, in the same order,
as :class:`~perception.tracking.kalman_filter.KalmanFilter` computes the non-zero entries
(its products with F and with ``S⁻¹`` only add exact zeros), so both filters give
identical states; ``tests/perception/tracking/test_tracking_kalman_blocks.py`` checks it.

Layout: means ``(T, 8)`` as the full filter (``x, y, a, h, vx, vy, va, vh``); covariance
blocks ``(T, 4, 4)`` where ``blocks[:, 0]`` is ``P[i, i]`` (position variance per
coordinate ``i``), ``blocks[:, 1]`` ``P[i, i + 4]``, ``blocks[:, 2]`` ``P[i + 4, i]`` and
``blocks[:, 3]`` ``P[i + 4, i + 4]`` (velocity variance). Units: px, px² (the aspect ratio
is unitless), per frame.
"""

from __future__ import annotations

import numpy as np

from perception.tracking.kalman_filter import _Q_CONST, _R_CONST, _R_STD, _W_STD, KalmanFilter

_IDX = np.arange(4)
_FULL = KalmanFilter()
# Q's diagonal as flat blocks: per unit height (pp and vv entries), constants, float32 copy.
_W16 = np.concatenate([_W_STD[:4], np.zeros(8), _W_STD[4:]])
_W16_32 = _W16.astype(np.float32)
_Q16 = np.concatenate([_Q_CONST[:4], np.zeros(8), _Q_CONST[4:]])
# Flat blocks [pp, pv, vp, vv] @ _PAIR_SUMS = [pp + pv, pv + vv, vp + vv, vv];
# that @ _FOLD = [(pp + pv) + (vp + vv), pv + vv, vp + vv, vv].
_PAIR_SUMS = np.zeros((16, 16))
_PAIR_SUMS[_IDX, _IDX] = _PAIR_SUMS[_IDX + 4, _IDX] = 1.0
_PAIR_SUMS[_IDX + 4, _IDX + 4] = _PAIR_SUMS[_IDX + 12, _IDX + 4] = 1.0
_PAIR_SUMS[_IDX + 8, _IDX + 8] = _PAIR_SUMS[_IDX + 12, _IDX + 8] = 1.0
_PAIR_SUMS[_IDX + 12, _IDX + 12] = 1.0
_FOLD = np.eye(16)
_FOLD[_IDX + 8, _IDX] = 1.0


class BlockKalmanFilter:
    """Batched constant-velocity Kalman filter over ``(T, 4, 4)`` covariance blocks."""

    def initiate(self, measurements: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """New states from ``(N, 4)`` float32 ``x, y, a, h``: means ``(N, 8)``, blocks
        ``(N, 4, 4)`` — :meth:`KalmanFilter.initiate`'s, in block form (new tracks only,
        not a per-frame cost)."""
        mean, cov = _FULL.initiate(measurements)
        return mean, full_to_blocks(cov)

    def predict(
        self, mean: np.ndarray, blocks: np.ndarray, fresh: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """One step (dt = 1 frame): ``x += v``; ``P = F P Fᵀ + Q``.

        Args:
            mean: ``(T, 8)``; blocks: ``(T, 4, 4)``.
            fresh: optional ``(T,)`` bool, rows never predicted before (their noise comes
                from the float32 height, as in the reference).
        """
        t = len(mean)
        h = mean[:, 3:4]
        if fresh is not None and fresh.any():
            std32 = (h.astype(np.float32) * _W16_32).astype(np.float64)
            q = np.where(fresh[:, None], std32, h * _W16)
        else:
            q = h * _W16
        np.square(q, out=q)
        q += _Q16
        new_mean = mean.copy()
        new_mean[:, :4] += mean[:, 4:]
        # (F P Fᵀ) entries ((pp + pv) + (vp + vv)), pv + vv, vp + vv, vv as two 0/1 matrix
        # products of the flat blocks: every output sums at most two non-zero terms, so the
        # products are exact and keep the full filter's grouping.
        new = np.matmul(np.matmul(blocks.reshape(t, 16), _PAIR_SUMS), _FOLD)
        new += q
        return new_mean, new.reshape(t, 4, 4)

    def innovation_inverse(self, mean: np.ndarray, blocks: np.ndarray) -> np.ndarray:
        """``(T, 4)`` diagonals of ``S⁻¹``, ``S = H P Hᵀ + R``.

        Raises:
            numpy.linalg.LinAlgError: when some ``S`` is singular (a zero variance).
        """
        s = blocks[:, 0] + (np.square(mean[:, 3:4] * _R_STD) + _R_CONST)
        if not np.minimum.reduce(s, axis=None) > 0:  # a zero variance, or NaN somewhere
            if (s == 0).any():
                raise np.linalg.LinAlgError("Singular matrix")
            with np.errstate(invalid="ignore"):
                return 1.0 / s  # NaN propagates
        return 1.0 / s

    def gating_distance(
        self, mean: np.ndarray, s_inv: np.ndarray, measurements: np.ndarray
    ) -> np.ndarray:
        """``(T, N)`` squared Mahalanobis distances of ``(N, 4)`` measurements to the
        ``(T, 8)`` states with ``(T, 4)`` inverse innovation diagonals ``s_inv``."""
        d = measurements[None, :, :] - mean[:, None, :4]  # (T, N, 4)
        return np.add.reduce(d * s_inv[:, None, :] * d, axis=2)

    def update(
        self, mean: np.ndarray, blocks: np.ndarray, measurements: np.ndarray, s_inv: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Measurement update of ``M`` tracks, one ``(4,)`` measurement each.

        ``K = P Hᵀ S⁻¹`` has the per-coordinate gains ``kp = pp s⁻¹`` and ``kv = vp s⁻¹``;
        ``x += K (z - H x)``; ``P -= K (H P)``.
        """
        m = len(mean)
        gain = blocks[:, 0::2] * s_inv[:, None, :]  # (M, 2, 4): kp, kv
        innovation = measurements - mean[:, :4]
        new_mean = mean + (gain * innovation[:, None, :]).reshape(m, 8)
        # (K H P) blocks: kp pp, kp pv, kv pp, kv pv.
        new_blocks = blocks - (gain[:, :, None, :] * blocks[:, None, 0:2, :]).reshape(m, 4, 4)
        return new_mean, new_blocks


def blocks_to_full(blocks: np.ndarray) -> np.ndarray:
    """``(T, 4, 4)`` blocks → ``(T, 8, 8)`` covariances."""
    cov = np.zeros((len(blocks), 8, 8))
    cov[:, _IDX, _IDX] = blocks[:, 0]
    cov[:, _IDX, _IDX + 4] = blocks[:, 1]
    cov[:, _IDX + 4, _IDX] = blocks[:, 2]
    cov[:, _IDX + 4, _IDX + 4] = blocks[:, 3]
    return cov


def full_to_blocks(cov: np.ndarray) -> np.ndarray:
    """``(T, 8, 8)`` covariances (of the block form) → ``(T, 4, 4)`` blocks."""
    return np.stack(
        [
            cov[:, _IDX, _IDX],
            cov[:, _IDX, _IDX + 4],
            cov[:, _IDX + 4, _IDX],
            cov[:, _IDX + 4, _IDX + 4],
        ],
        axis=1,
    )
