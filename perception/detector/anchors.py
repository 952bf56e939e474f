"""Anchor priors by k-means over label sizes with distance 1 − IoU (YOLOv2/v3's recipe).

Boxes are compared by shape only, as if they shared a corner: IoU of ``(w1, h1)`` and
``(w2, h2)`` is ``min(w)·min(h) / (w1·h1 + w2·h2 − min(w)·min(h))``. Sizes are in pixels of
the network input (labels letterboxed to ``input_size``).
"""

from __future__ import annotations

import numpy as np


def wh_iou(wh_a: np.ndarray, wh_b: np.ndarray) -> np.ndarray:
    """Shape IoU between ``(N, 2)`` and ``(K, 2)`` sizes → ``(N, K)`` in [0, 1]."""
    inter = np.minimum(wh_a[:, None, 0], wh_b[None, :, 0]) * np.minimum(
        wh_a[:, None, 1], wh_b[None, :, 1]
    )
    union = wh_a[:, None].prod(-1) + wh_b[None, :].prod(-1) - inter
    return inter / np.maximum(union, 1e-12)


def kmeans_anchors(
    wh: np.ndarray, k: int = 6, seed: int = 0, iterations: int = 300, restarts: int = 5
) -> tuple[np.ndarray, float]:
    """Cluster box sizes into ``k`` anchors.

    Args:
        wh: ``(N, 2)`` box widths and heights (pixels), N ≥ k.
        k: number of anchors (6 for the improved head, 9 for the standard one).
        seed: seeds the k-means++ initialisation; same seed, same anchors.
        iterations: maximum Lloyd iterations per restart.
        restarts: independent initialisations; the one with the best mean IoU wins.

    Returns:
        ``(anchors (k, 2) sorted by area ascending, mean best IoU of the boxes in [0, 1])``.
        Each centre is the median of its cluster (robust, as in Darknet ports).
    """
    wh = np.asarray(wh, dtype=np.float64).reshape(-1, 2)
    wh = wh[(wh > 0).all(axis=1)]
    if len(wh) < k:
        raise ValueError(f"k-means needs at least k={k} boxes, got {len(wh)}")
    rng = np.random.default_rng(seed)
    best: tuple[np.ndarray, float] | None = None
    for _ in range(restarts):
        centres = _kmeanspp_init(wh, k, rng)
        for _ in range(iterations):
            assign = np.argmax(wh_iou(wh, centres), axis=1)
            new = np.array(
                [np.median(wh[assign == j], axis=0) if np.any(assign == j) else centres[j]
                 for j in range(k)]
            )
            if np.allclose(new, centres):
                break
            centres = new
        score = float(wh_iou(wh, centres).max(axis=1).mean())
        if best is None or score > best[1]:
            best = (centres, score)
    assert best is not None
    centres = best[0][np.argsort(best[0].prod(axis=1))]
    return centres.astype(np.float32), best[1]


def _kmeanspp_init(wh: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """k-means++ seeding under the 1 − IoU distance."""
    centres = [wh[rng.integers(len(wh))]]
    for _ in range(1, k):
        dist = 1.0 - wh_iou(wh, np.array(centres)).max(axis=1)
        p = dist**2
        total = p.sum()
        idx = rng.integers(len(wh)) if total <= 0 else rng.choice(len(wh), p=p / total)
        centres.append(wh[idx])
    return np.array(centres, dtype=np.float64)


def split_by_scale(anchors: np.ndarray, num_scales: int) -> np.ndarray:
    """Area-sorted ``(3·S, 2)`` anchors → ``(S, 3, 2)``, largest three first (13×13 scale)."""
    order = np.argsort(anchors.prod(axis=1))[::-1]
    ordered = anchors[order].reshape(num_scales, 3, 2)
    return ordered[:, ::-1].copy()  # each scale's three from small to large
