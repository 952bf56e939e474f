"""The Wilson score interval on hand-computed values."""

from __future__ import annotations

import pytest

from paddysim.hazard.wilson import Z95, trials_for_lower, wilson_interval, wilson_lower


def test_half_of_ten():
    # p = 0.5, z² = 3.8415: centre 0.5 + z²/20 = 0.69207, half z sqrt(0.025 + z²/400)
    # = 0.36458, scale 1 + z²/10 = 1.38415
    lo, hi = wilson_interval(5, 10)
    assert lo == pytest.approx(0.23659, abs=1e-5)
    assert hi == pytest.approx(0.76341, abs=1e-5)


def test_all_or_none_of_ten():
    z2 = Z95 ** 2
    assert wilson_lower(10, 10) == pytest.approx(10 / (10 + z2), abs=1e-12)  # 0.72247
    assert wilson_lower(10, 10) == pytest.approx(0.72247, abs=1e-5)
    assert wilson_interval(0, 10) == pytest.approx((0.0, z2 / (10 + z2)), abs=1e-12)


def test_one_of_four_and_no_trials():
    # p = 0.25: centre 0.25 + z²/8 = 0.73019, half z sqrt(0.046875 + z²/64) = 0.64622,
    # scale 1 + z²/4 = 1.96036
    assert wilson_interval(1, 4) == pytest.approx((0.04559, 0.69936), abs=1e-5)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(5, 4)


def test_trials_needed_for_a_lower_bound():
    # n / (n + z²) >= b  ⇔  n >= b z² / (1 - b): 380.3 → 381 for 0.99, 72.99 → 73 for 0.95
    assert trials_for_lower(0.99) == 381
    assert wilson_lower(381, 381) >= 0.99 > wilson_lower(380, 380)
    assert trials_for_lower(0.95) == 73
    assert trials_for_lower(0.0) == 0
