"""The Wilson score interval of a binomial proportion: how sure ``k`` successes in ``n``
trials make us of the true rate. Unlike ``k / n ± z·se`` it stays inside [0, 1] and is
not degenerate at ``k = 0`` or ``k = n`` (``n`` of ``n`` gives a lower bound of
``n / (n + z²)``, so a lower bound of 0.99 needs at least 381 clean trials at 95 %)."""

from __future__ import annotations

import math

Z95 = 1.959963984540054  # two-sided 95 %: the standard normal's 0.975 quantile


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """(lower, upper) bounds of the success rate after ``k`` successes in ``n`` trials;
    ``(0.0, 1.0)`` when ``n`` is 0."""
    if not 0 <= k <= n:
        raise ValueError(f"successes {k} must be within 0..{n}")
    if n == 0:
        return 0.0, 1.0
    p = k / n
    z2 = z * z
    centre = p + z2 / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    scale = 1 + z2 / n
    return max(0.0, (centre - half) / scale), min(1.0, (centre + half) / scale)


def wilson_lower(k: int, n: int, z: float = Z95) -> float:
    """The interval's lower bound (see :func:`wilson_interval`)."""
    return wilson_interval(k, n, z)[0]


def trials_for_lower(bound: float, z: float = Z95) -> int:
    """The fewest trials, all successes, whose lower bound reaches ``bound`` (< 1):
    ``n / (n + z²) >= bound`` ⇔ ``n >= bound z² / (1 - bound)``."""
    if not 0 <= bound < 1:
        raise ValueError(f"bound {bound} must be within [0, 1)")
    n = math.ceil(bound * z * z / (1 - bound) - 1e-12)
    while n > 0 and wilson_lower(n - 1, n - 1, z) >= bound:  # guard rounding at the edge
        n -= 1
    while wilson_lower(n, n, z) < bound:
        n += 1
    return n
