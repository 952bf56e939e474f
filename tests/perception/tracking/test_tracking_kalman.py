"""Kalman filter: hand-computed values, and agreement with the plain reference formulas."""

from __future__ import annotations

import numpy as np
from tracking_slow_reference import kf_gating, kf_initiate, kf_predict, kf_update

from perception.tracking.kalman_filter import KalmanFilter

KF = KalmanFilter()
Z0 = np.array([[100.0, 200.0, 0.5, 100.0]], dtype=np.float32)


def test_initiate_hand_values() -> None:
    mean, cov = KF.initiate(Z0)
    np.testing.assert_array_equal(mean[0], [100, 200, 0.5, 100, 0, 0, 0, 0])
    # std: 2/20 * h = 10 px, 10/160 * h = 6.25 px/frame, 1e-2 and 1e-5 for the ratio.
    np.testing.assert_allclose(
        np.diag(cov[0]), [100, 100, 1e-4, 100, 39.0625, 39.0625, 1e-10, 39.0625], rtol=1e-12
    )
    assert np.count_nonzero(cov[0] - np.diag(np.diag(cov[0]))) == 0


def test_predict_then_update_hand_values() -> None:
    mean, cov = KF.initiate(Z0)
    mean, cov = KF.predict(mean, cov)
    np.testing.assert_array_equal(mean[0, :4], [100, 200, 0.5, 100])  # zero velocity
    # P_xx = 100 + 39.0625 + (h/20)^2 = 164.0625; P_x,vx = 39.0625; P_vx = 39.0625 + (h/160)^2.
    assert cov[0, 0, 0] == 164.0625
    assert cov[0, 0, 4] == 39.0625
    assert cov[0, 4, 4] == 39.0625 + 0.390625
    z = np.array([[110.0, 200.0, 0.5, 100.0]])
    new_mean, new_cov = KF.update(mean, cov, z)
    s_xx = 164.0625 + 25.0  # + (h/20)^2 measurement noise
    np.testing.assert_allclose(new_mean[0, 0], 100 + 10 * 164.0625 / s_xx, rtol=1e-12)
    np.testing.assert_allclose(new_mean[0, 4], 10 * 39.0625 / s_xx, rtol=1e-12)
    np.testing.assert_allclose(
        new_mean[0, [1, 2, 3, 5, 6, 7]], [200, 0.5, 100, 0, 0, 0], atol=1e-12
    )
    np.testing.assert_allclose(new_cov[0, 0, 0], 164.0625 - 164.0625**2 / s_xx, rtol=1e-12)


def test_gating_distance_hand_value() -> None:
    mean, cov = KF.predict(*KF.initiate(Z0))
    z = np.array([[110.0, 200.0, 0.5, 100.0], [100.0, 200.0, 0.5, 100.0]], dtype=np.float32)
    d = KF.gating_distance(mean, cov, z)
    np.testing.assert_allclose(d[0], [100 / 189.0625, 0.0], atol=1e-12)


def test_batched_filter_matches_reference_formulas() -> None:
    rng = np.random.default_rng(3)
    z = np.c_[rng.uniform(0, 600, (6, 2)), rng.uniform(0.3, 0.8, 6), rng.uniform(40, 200, 6)]
    z = z.astype(np.float32)
    mean, cov = KF.initiate(z)
    ref = [kf_initiate(zz) for zz in z]
    fresh = np.ones(6, dtype=bool)
    for step in range(5):
        ref_mean, ref_cov = np.array([m for m, _ in ref]), np.array([c for _, c in ref])
        # Prediction from the same state is bit-exact (0/1 products; the reference's
        # float32 first step for fresh tracks).
        pm, pc = KF.predict(ref_mean, ref_cov, fresh if step == 0 else None)
        ref = [kf_predict(m, c) for m, c in ref]
        np.testing.assert_array_equal(pm, np.array([m for m, _ in ref]))
        np.testing.assert_array_equal(pc, np.array([c for _, c in ref]))
        mean, cov = KF.predict(mean, cov, fresh if step == 0 else None)
        meas = (z + rng.normal(0, 2, z.shape)).astype(np.float32)
        gd = KF.gating_distance(mean, cov, meas)
        for i, (m, c) in enumerate(ref):
            np.testing.assert_allclose(gd[i], kf_gating(m, c, meas), rtol=1e-9)
        mean, cov = KF.update(mean, cov, meas)
        ref = [kf_update(m, c, zz) for (m, c), zz in zip(ref, meas, strict=True)]
        np.testing.assert_allclose(mean, np.array([m for m, _ in ref]), rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(cov, np.array([c for _, c in ref]), rtol=1e-8, atol=1e-9)
