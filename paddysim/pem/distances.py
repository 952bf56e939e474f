"""Two-sample distances between 1-D samples: Kolmogorov–Smirnov and Wasserstein-1, and the
split of the real samples into two halves for the sampling noise floor."""

from __future__ import annotations

import numpy as np


def _ecdfs(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    grid = np.unique(np.concatenate([a, b]))
    fa = np.searchsorted(np.sort(a), grid, side="right") / len(a)
    fb = np.searchsorted(np.sort(b), grid, side="right") / len(b)
    return grid, fa, fb


def ks(a, b) -> float:
    """sup_x |F_a(x) - F_b(x)| of the empirical CDFs (0..1); NaN when a side is empty."""
    a, b = np.asarray(a, float).ravel(), np.asarray(b, float).ravel()
    if not len(a) or not len(b):
        return float("nan")
    _, fa, fb = _ecdfs(a, b)
    return float(np.max(np.abs(fa - fb)))


def wasserstein(a, b) -> float:
    """Integral of |F_a - F_b| dx (the earth mover's distance, in the samples' unit)."""
    a, b = np.asarray(a, float).ravel(), np.asarray(b, float).ravel()
    if not len(a) or not len(b):
        return float("nan")
    grid, fa, fb = _ecdfs(a, b)
    return float(np.sum(np.abs(fa - fb)[:-1] * np.diff(grid)))


def halves(groups: list, sizes: list[int], seed: int = 0) -> tuple[set, set]:
    """Split ``groups`` (e.g. objects, whose samples are correlated, so they stay together)
    into two sets of about equal total ``sizes``: shuffled with ``seed``, each group goes
    to the half holding fewer samples so far."""
    order = np.random.default_rng(seed).permutation(len(groups))
    one, two, n1, n2 = set(), set(), 0, 0
    for i in order:
        if n1 <= n2:
            one.add(groups[i])
            n1 += sizes[i]
        else:
            two.add(groups[i])
            n2 += sizes[i]
    return one, two
