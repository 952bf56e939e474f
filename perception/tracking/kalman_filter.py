"""Constant-velocity Kalman filter for boxes in image space, batched over tracks.

State per track (8,): ``x, y, a, h, vx, vy, va, vh`` — box centre (px), aspect ratio w/h,
height (px) and their velocities per frame (dt = 1 frame). Measurement (4,): ``x, y, a, h``.
Noise standard deviations scale with the box height: position weight 1/20, velocity weight
1/160, exactly as the reference deep SORT (Wojke et al. 2017). Every function takes stacked
arrays — means ``(T, 8)``, covariances ``(T, 8, 8)`` — so one numpy call serves all tracks.

Numerical fidelity: the reference builds a new track from a float32 measurement, so its first
noise terms are computed in float32; :meth:`KalmanFilter.initiate` and
:meth:`KalmanFilter.predict` (``fresh`` rows) reproduce that. ``F P Fᵀ`` is computed
with the same additions, in the same grouping, as the reference's ``multi_dot``.
"""

from __future__ import annotations

import numpy as np

try:  # numpy's batched inverse without its Python wrapper (a few µs per call)
    from numpy.linalg import _umath_linalg

    def _inv(a: np.ndarray) -> np.ndarray:
        out = _umath_linalg.inv(a, signature="d->d")
        total = float(np.add.reduce(out, axis=None))  # not finite if any entry is not
        if total - total != 0.0:  # (or if a finite sum overflows: then just slower)
            return np.linalg.inv(a)  # raises LinAlgError for a singular matrix
        return out
except (ImportError, AttributeError):  # pragma: no cover - other numpy layouts
    _inv = np.linalg.inv

#: 0.95 quantile of the chi-square distribution, by degrees of freedom (MATLAB's chi2inv),
#: the Mahalanobis gating threshold.
CHI2INV95: dict[int, float] = {
    1: 3.8415,
    2: 5.9915,
    3: 7.8147,
    4: 9.4877,
    5: 11.070,
    6: 12.592,
    7: 14.067,
    8: 15.507,
    9: 16.919,
}

STD_WEIGHT_POSITION = 1.0 / 20
STD_WEIGHT_VELOCITY = 1.0 / 160
# Squares of the reference's constant standard deviations (computed, not typed, so that
# they round exactly as the reference's ``np.square``).
_VAR_A_INIT = float(np.square(1e-2))
_VAR_VA_INIT = float(np.square(1e-5))
_VAR_A_MEAS = float(np.square(1e-1))
_F = np.eye(8)
_F[:4, 4:] = np.eye(4)
_F_T = _F.T.copy()
# std of Q per unit height; the constant entries come from _Q_CONST (0 * h + c = c).
_W_STD = np.array(
    [STD_WEIGHT_POSITION] * 2
    + [0.0, STD_WEIGHT_POSITION]
    + [STD_WEIGHT_VELOCITY] * 2
    + [0.0, STD_WEIGHT_VELOCITY]
)
_Q_CONST = np.array([0.0, 0.0, _VAR_A_INIT, 0.0, 0.0, 0.0, _VAR_VA_INIT, 0.0])
# std of R per unit height, and its constant: square(std) + const is
# [r, r, 0.01, r] with r = square(wp h) exactly (0 * h = 0, x + 0 = x).
_R_STD = np.array([STD_WEIGHT_POSITION, STD_WEIGHT_POSITION, 0.0, STD_WEIGHT_POSITION])
_R_CONST = np.array([0.0, 0.0, _VAR_A_MEAS, 0.0])


class KalmanFilter:
    """Batched Kalman filter with the reference's motion and observation noise."""

    ndim = 4

    def initiate(self, measurements: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """New track states from unassociated measurements.

        Args:
            measurements: ``(N, 4)`` float32 ``x, y, a, h`` (px, ratio, px).

        Returns:
            means ``(N, 8)`` float64 with zero velocities, covariances ``(N, 8, 8)`` float64.
        """
        z = np.asarray(measurements, dtype=np.float32)
        n = len(z)
        mean = np.zeros((n, 8))
        mean[:, :4] = z
        h = z[:, 3]
        pos = (2 * STD_WEIGHT_POSITION) * h  # float32 arithmetic, as the reference
        vel = (10 * STD_WEIGHT_VELOCITY) * h
        std = np.empty((n, 8))
        std[:, 0] = pos
        std[:, 1] = pos
        std[:, 2] = 1e-2
        std[:, 3] = pos
        std[:, 4] = vel
        std[:, 5] = vel
        std[:, 6] = 1e-5
        std[:, 7] = vel
        cov = np.zeros((n, 8, 8))
        idx = np.arange(8)
        cov[:, idx, idx] = np.square(std)
        return mean, cov

    def predict(
        self, mean: np.ndarray, cov: np.ndarray, fresh: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """One prediction step (dt = 1 frame) for all tracks.

        Args:
            mean: ``(T, 8)`` states.
            cov: ``(T, 8, 8)`` covariances.
            fresh: optional ``(T,)`` bool, rows never predicted before (their noise is
                computed from the float32 height, as in the reference).

        Returns:
            New ``(T, 8)`` means and ``(T, 8, 8)`` covariances.
        """
        h = mean[:, 3:4]
        if fresh is not None and fresh.any():
            std32 = (h.astype(np.float32) * _W_STD.astype(np.float32)).astype(np.float64)
            std = np.where(fresh[:, None], std32, h * _W_STD)
        else:
            std = h * _W_STD
        # F x and F (P Fᵀ): F's entries are 0 and 1 and every sum has at most two non-zero
        # terms, so these products equal the reference's multi_dot bit for bit.
        new_mean = np.matmul(mean, _F_T)
        new_cov = np.matmul(_F, np.matmul(cov, _F_T))
        # Q's diagonal: squares of [wp h, wp h, 1e-2, wp h, wv h, wv h, 1e-5, wv h].
        np.square(std, out=std)
        std += _Q_CONST
        new_cov.reshape(len(mean), 64)[:, ::9] += std
        return new_mean, new_cov

    def project(self, mean: np.ndarray, cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Project states into measurement space.

        Returns:
            ``(T, 4)`` projected means and ``(T, 4, 4)`` innovation covariances ``H P Hᵀ + R``.
        """
        # R's diagonal: squares of [wp h, wp h, 0, wp h] plus [0, 0, 1e-1², 0].
        std = mean[:, 3:4] * _R_STD
        s = cov[:, :4, :4].copy()
        s.reshape(len(mean), 16)[:, ::5] += np.square(std) + _R_CONST
        return mean[:, :4], s

    def update(
        self,
        mean: np.ndarray,
        cov: np.ndarray,
        measurements: np.ndarray,
        s_inv: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Measurement update of ``M`` tracks with one measurement each.

        Args:
            mean: ``(M, 8)``; cov: ``(M, 8, 8)``; measurements: ``(M, 4)`` ``x, y, a, h``.
            s_inv: optional ``(M, 4, 4)`` inverse innovation covariances of these states
                (from :meth:`innovation_inverse`), to skip recomputing them.

        Returns:
            Corrected ``(M, 8)`` means and ``(M, 8, 8)`` covariances.
        """
        if s_inv is None:
            s_inv = self.innovation_inverse(mean, cov)
        gain = np.matmul(cov[:, :, :4], s_inv)  # K = P Hᵀ S⁻¹, (M, 8, 4)
        innovation = measurements - mean[:, :4]
        new_mean = mean + np.matmul(gain, innovation[:, :, None])[:, :, 0]
        # K S Kᵀ = K (H P): one product fewer, the same matrix.
        new_cov = cov - np.matmul(gain, cov[:, :4, :])
        return new_mean, new_cov

    def innovation_inverse(self, mean: np.ndarray, cov: np.ndarray) -> np.ndarray:
        """``(T, 4, 4)`` inverses of the innovation covariances ``H P Hᵀ + R``."""
        return _inv(self.project(mean, cov)[1])

    def gating_distance(
        self,
        mean: np.ndarray,
        cov: np.ndarray,
        measurements: np.ndarray,
        only_position: bool = False,
        s_inv: np.ndarray | None = None,
    ) -> np.ndarray:
        """Squared Mahalanobis distance of every measurement to every track.

        Args:
            mean: ``(T, 8)``; cov: ``(T, 8, 8)``; measurements: ``(N, 4)`` ``x, y, a, h``.
            only_position: use the centre ``x, y`` only (2 degrees of freedom).
            s_inv: optional precomputed ``(T, 4, 4)`` from :meth:`innovation_inverse`.

        Returns:
            ``(T, N)`` squared distances; compare with ``CHI2INV95[4]`` (or ``[2]``).
        """
        if only_position:
            proj_mean, s = self.project(mean, cov)
            d = measurements[None, :, :2] - proj_mean[:, None, :2]
            y = np.matmul(d, np.linalg.inv(s[:, :2, :2]))
            return (y * d).sum(axis=2)
        if s_inv is None:
            s_inv = self.innovation_inverse(mean, cov)
        d = measurements[None, :, :] - mean[:, None, :4]  # (T, N, 4)
        return np.add.reduce(np.matmul(d, s_inv) * d, axis=2)
