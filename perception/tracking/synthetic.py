"""Random multi-target detection sequences (tests and the benchmark use them)."""

from __future__ import annotations

import numpy as np


def random_sequence(
    seed: int = 0,
    frames: int = 120,
    targets: int = 8,
    dim: int = 16,
    p_miss: float = 0.1,
    p_false: float = 0.3,
    feature_noise: float = 0.25,
) -> list[np.ndarray]:
    """Per frame an array ``(N, 6 + dim)``: tlwh (px), confidence, class, feature.

    Targets enter and leave at random frames, move with constant velocity plus jitter,
    are missed with probability ``p_miss``; false positives have random boxes.
    """
    rng = np.random.default_rng(seed)
    start = rng.integers(0, frames // 2, targets)
    stop = np.minimum(frames, start + rng.integers(frames // 4, frames, targets))
    pos = rng.uniform([0, 0], [600, 300], (targets, 2))
    vel = rng.normal(0, 3, (targets, 2))
    size = rng.uniform([20, 50], [60, 150], (targets, 2))
    proto = rng.normal(size=(targets, dim))
    cls = rng.integers(0, 2, targets)
    seq = []
    for k in range(frames):
        rows = []
        for t in range(targets):
            if not start[t] <= k < stop[t] or rng.random() < p_miss:
                continue
            xy = pos[t] + vel[t] * (k - start[t]) + rng.normal(0, 1.5, 2)
            wh = size[t] * (1 + rng.normal(0, 0.03, 2))
            feat = proto[t] + rng.normal(0, feature_noise, dim)
            c = cls[t] if rng.random() > 0.1 else 1 - cls[t]
            rows.append(np.r_[xy, wh, rng.uniform(0.5, 1.0), c, feat])
        if rng.random() < p_false:
            rows.append(
                np.r_[
                    rng.uniform(0, 600, 2),
                    rng.uniform(20, 80, 2),
                    rng.uniform(0.1, 0.9),
                    0,
                    rng.normal(size=dim),
                ]
            )
        seq.append(np.array(rows).reshape(-1, 6 + dim))
    return seq
