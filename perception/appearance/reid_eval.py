"""Re-identification scores of an appearance descriptor on identity crops.

The tracker needs a descriptor that tells a track's own object from the others *in the
same scene*, across a gap of time. So each query crop is ranked against a gallery of
crops from its own scene (its *group*: in a ``--lookalikes`` dataset, actors of a class
in one outfit or coat), from which the query's own identity contributes only crops at
least ``min_gap`` frames away from the query (the near-duplicate neighbours in time
would make the task trivial). ``scope="all"`` ranks against every crop of the set
instead (the older, easier protocol of the encoder card).

Scores (Zheng et al. 2015's re-ID protocol): rank-1, the share of queries whose most
similar gallery crop is of their identity, and mAP, the mean over queries of the
average precision of the ranking. Ties in similarity are broken at random (seeded), so
a constant descriptor scores chance, not the order the crops were read in.
"""

from __future__ import annotations

import numpy as np


def average_precision(relevant_in_rank_order: np.ndarray) -> float:
    """AP of one ranking: ``(G,)`` bool, True where the gallery item at that rank is of
    the query's identity. The mean of precision at each relevant item's rank."""
    hits = np.flatnonzero(relevant_in_rank_order)
    if len(hits) == 0:
        return float("nan")
    return float(np.mean(np.arange(1, len(hits) + 1) / (hits + 1)))


def reid_scores(features: np.ndarray, labels: np.ndarray, groups: np.ndarray,
                frames: np.ndarray, min_gap: int = 2, scope: str = "group",
                seed: int = 0) -> dict:
    """Rank-1 and mAP over every usable query.

    Args:
        features: ``(N, D)`` descriptors; similarity is their dot product, so pass them
            L2-normalised for cosine (the CNN's and the histogram's are).
        labels: ``(N,)`` identity of each crop.
        groups: ``(N,)`` scene (look-alike group) of each crop.
        frames: ``(N,)`` frame index of each crop within its scene.
        min_gap: a crop of the query's identity joins the gallery only this many frames
            or more away from the query.
        scope: ``group`` (gallery = the query's scene) or ``all`` (every crop).
        seed: for breaking ties.

    Returns ``{"rank1", "mAP", "queries"}``; a query counts when its gallery holds at
    least one crop of its identity and one of another.
    """
    if scope not in ("group", "all"):
        raise ValueError(f"scope must be 'group' or 'all', got {scope!r}")
    features = np.asarray(features, dtype=np.float64)
    labels, groups, frames = np.asarray(labels), np.asarray(groups), np.asarray(frames)
    tie_break = np.random.default_rng(seed).random(len(labels))
    sims = features @ features.T
    aps, tops = [], []
    for q in range(len(labels)):
        same = labels == labels[q]
        gallery = np.ones(len(labels), dtype=bool) if scope == "all" else groups == groups[q]
        gallery &= ~(same & (np.abs(frames - frames[q]) < min_gap))
        gallery[q] = False
        idx = np.flatnonzero(gallery)
        relevant = same[idx]
        if not relevant.any() or relevant.all():
            continue
        order = np.lexsort((tie_break[idx], -sims[q, idx]))  # by similarity, then at random
        ranked = relevant[order]
        aps.append(average_precision(ranked))
        tops.append(bool(ranked[0]))
    if not aps:
        return {"rank1": float("nan"), "mAP": float("nan"), "queries": 0}
    return {"rank1": float(np.mean(tops)), "mAP": float(np.mean(aps)), "queries": len(aps)}
