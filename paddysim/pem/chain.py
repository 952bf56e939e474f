"""Temporally correlated misses: a two-state (hit / miss) Markov chain per track.

The fit counts, per range bin (of the current frame), the transitions between
consecutive in-view frames of one object: after a hit, how often a miss follows; after a
miss, how often a hit follows. From ``a = P(miss | hit)`` and ``b = P(hit | miss)`` the
chain's persistence is ``lam = 1 - a - b`` (the lag-1 autocorrelation of the hit
indicator; 0 for independent draws). The sampler keeps the detection table's marginal
``p`` for each object-frame (class, posture, range, visibility) and adds the fitted
persistence::

    P(hit | hit before)  = p + lam (1 - p)
    P(hit | miss before) = p (1 - lam)

which has the stationary hit rate ``p`` and the lag-1 correlation ``lam``; with ``p`` the
bin's own hit rate these are exactly the fitted ``1 - a`` and ``b``.
"""

from __future__ import annotations

MIN_OPPORTUNITIES = 10  # per state, for a bin's own persistence (else the pooled one)


def count_transitions(sequences: list[tuple[list[int], list[bool]]], n_bins: int) -> dict:
    """The ``miss_chain`` section from ``sequences``: per object stretch (frames in view,
    consecutive), its range bins and hit flags. ``{"after_hit", "miss_after_hit",
    "after_miss", "hit_after_miss"}``: lists of ``n_bins`` counts, by the range bin of the
    second frame of each pair."""
    out = {k: [0] * n_bins for k in ("after_hit", "miss_after_hit", "after_miss",
                                     "hit_after_miss")}
    for rbs, hits in sequences:
        for i in range(1, len(hits)):
            rb = rbs[i]
            if hits[i - 1]:
                out["after_hit"][rb] += 1
                out["miss_after_hit"][rb] += not hits[i]
            else:
                out["after_miss"][rb] += 1
                out["hit_after_miss"][rb] += bool(hits[i])
    out["min_opportunities"] = MIN_OPPORTUNITIES
    return out


def persistence(section: dict) -> tuple[list[float], float]:
    """(per range bin lam, pooled lam), each clipped to [0, 0.99]; a bin with fewer than
    ``min_opportunities`` pairs after a hit or after a miss takes the pooled value (0 when
    the pooled counts are short too)."""
    need = int(section.get("min_opportunities", MIN_OPPORTUNITIES))

    def lam(nh: int, mh: int, nm: int, hm: int) -> float | None:
        if nh < need or nm < need:
            return None
        return min(max(1.0 - mh / nh - hm / nm, 0.0), 0.99)

    pooled = lam(*(sum(section[k]) for k in ("after_hit", "miss_after_hit", "after_miss",
                                             "hit_after_miss")))
    pooled = 0.0 if pooled is None else pooled
    per_bin = []
    for nh, mh, nm, hm in zip(section["after_hit"], section["miss_after_hit"],
                              section["after_miss"], section["hit_after_miss"], strict=True):
        v = lam(nh, mh, nm, hm)
        per_bin.append(pooled if v is None else v)
    return per_bin, pooled


def p_hit(p: float, lam: float, previous: bool | None) -> float:
    """P(hit now) from the marginal ``p``, the persistence ``lam`` and the previous frame
    (None: not in view then, so the marginal)."""
    if previous is None:
        return p
    return p + lam * (1.0 - p) if previous else p * (1.0 - lam)
