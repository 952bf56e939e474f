"""The block Kalman filter the tracker runs equals the full 8×8 filter bit for bit."""

import numpy as np
import pytest

from perception.tracking.kalman_blocks import BlockKalmanFilter, blocks_to_full
from perception.tracking.kalman_filter import KalmanFilter


def test_block_filter_is_bit_identical_to_full_filter() -> None:
    rng = np.random.default_rng(7)
    full, block = KalmanFilter(), BlockKalmanFilter()
    for _ in range(40):
        t = int(rng.integers(1, 8))
        z = np.c_[
            rng.uniform(0, 1000, (t, 2)),
            rng.uniform(0.2, 1.0, (t, 1)),
            rng.uniform(10, 300, (t, 1)),
        ].astype(np.float32)
        m1, c1 = full.initiate(z)
        m2, b2 = block.initiate(z)
        fresh: np.ndarray | None = np.ones(t, dtype=bool)
        for _ in range(15):
            m1, c1 = full.predict(m1, c1, fresh)
            m2, b2 = block.predict(m2, b2, fresh)
            fresh = None
            np.testing.assert_array_equal(m1, m2)
            np.testing.assert_array_equal(c1, blocks_to_full(b2))
            meas = (m1[:, :4] + rng.normal(0, 3, (t, 4)) * [1, 1, 0.01, 1]).astype(np.float32)
            s1, s2 = full.innovation_inverse(m1, c1), block.innovation_inverse(m2, b2)
            np.testing.assert_array_equal(np.diagonal(s1, axis1=1, axis2=2), s2)
            np.testing.assert_array_equal(
                full.gating_distance(m1, None, meas, s_inv=s1), block.gating_distance(m2, s2, meas)
            )
            if rng.random() < 0.8:
                m1, c1 = full.update(m1, c1, meas, s1)
                m2, b2 = block.update(m2, b2, meas, s2)
                np.testing.assert_array_equal(m1, m2)
                np.testing.assert_array_equal(c1, blocks_to_full(b2))


def test_zero_innovation_variance_is_an_error() -> None:
    block = BlockKalmanFilter()
    mean, _ = block.initiate(np.array([[10, 10, 0.5, 0]], dtype=np.float32))
    with pytest.raises(np.linalg.LinAlgError):  # h = 0 and no variance: S has a zero
        block.innovation_inverse(mean, np.zeros((1, 4, 4)))
