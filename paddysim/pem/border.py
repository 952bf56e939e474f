"""The box bottom of objects cut by the image's bottom edge (the ``box_border`` part of a
version 2 ``pem.json``).

Near the machine a body runs past the bottom of the image: its amodal box ends below the
last row. The edge errors of :mod:`paddysim.pem.edges` leave such frames out (their
reference box is not whole), and clipping a biased box to the image would put the box's
bottom exactly on the last row in every frame. The real stack does not do that: the
detector's box on a cut body ends on the last row or short of it (in the fit's runs from
0.55 to 1 of the image height, and a track keeps its share from frame to frame), and
deep SORT's Kalman box trails while the body grows, so the bottom that the ground
position is read from reaches the last row later, or never. A policy trained on the
clipped edge learns a cue (the box touching the bottom) that real tracks give late.

The fit keeps, per (class, range bin), the quantiles (:data:`LEVELS`) of the tracked box's
bottom as a share of the image height, clipped to 1, over the frames whose amodal bottom
lies below the image; a cell with fewer than :data:`MIN_SAMPLES` samples is fitted from
the nearest range bins of its class until it has them, and a class with fewer than that
in all its bins takes the quantiles of every class pooled. The sampler maps the track's
standardised AR(1) bottom-edge state through the cell's quantiles (a Gaussian copula), so
the bottom keeps the persistence the edge errors have.
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np

LEVELS = tuple(round(0.1 * k, 1) for k in range(11))  # quantile levels kept per cell
MIN_SAMPLES = 20


def bottom_share(ref: list[float] | tuple, box, image_height: float) -> float | None:
    """The bottom of ``box`` (x1, y1, x2, y2 px) as a share of the image height (clipped
    to 1) when the reference box ``ref`` ends below the image, else None."""
    if ref is None or ref[3] <= image_height:
        return None
    return min(float(box[3]), image_height) / image_height


def _quantiles(values: list[float]) -> list[float]:
    return [round(float(v), 5) for v in np.quantile(np.asarray(values, float), LEVELS)]


def fit_border(samples: list[tuple[str, int, float]], n_bins: int) -> dict:
    """The ``box_border`` section from ``samples``: (class, range bin, bottom share).

    Returns ``{"edge", "levels", "min_samples", "cells": [{class, range_bin, samples,
    pooled_bins: [first, last], quantiles}], "all": {samples, quantiles}}``; a cell's
    ``samples`` counts its own, ``pooled_bins`` the range bins its quantiles come from."""
    by_cell: dict[tuple[str, int], list[float]] = defaultdict(list)
    for cls, rb, share in samples:
        by_cell[(cls, int(rb))].append(float(share))
    per_class: dict[str, int] = defaultdict(int)
    for (cls, _), values in by_cell.items():
        per_class[cls] += len(values)
    cells = []
    for cls, rb in sorted(by_cell):
        if per_class[cls] < MIN_SAMPLES:
            continue  # too few in all: the class takes the quantiles of every class
        lo = hi = rb
        pool = list(by_cell[(cls, rb)])
        while len(pool) < MIN_SAMPLES:
            lo, hi = max(lo - 1, 0), min(hi + 1, n_bins - 1)
            pool = [v for b in range(lo, hi + 1) for v in by_cell.get((cls, b), [])]
        cells.append({"class": cls, "range_bin": rb, "samples": len(by_cell[(cls, rb)]),
                      "pooled_bins": [lo, hi], "quantiles": _quantiles(pool)})
    flat = [s for _, _, s in samples]
    return {"edge": "y2", "levels": list(LEVELS), "min_samples": MIN_SAMPLES,
            "cells": cells,
            "all": {"samples": len(flat), "quantiles": _quantiles(flat) if flat else None}}


class BorderTable:
    """Lookup of a fitted ``box_border`` section: the quantiles of a (class, range bin),
    else of the class's nearest fitted bin, else of all samples (None without any)."""

    def __init__(self, section: dict) -> None:
        self.levels = np.asarray(section["levels"], float)
        self._cells = {(c["class"], int(c["range_bin"])): np.asarray(c["quantiles"], float)
                       for c in section["cells"]}
        q = section["all"]["quantiles"]
        self._all = None if q is None else np.asarray(q, float)

    def quantiles(self, class_name: str, range_bin: int) -> np.ndarray | None:
        q = self._cells.get((class_name, range_bin))
        if q is not None:
            return q
        near = [rb for cls, rb in self._cells if cls == class_name]
        if near:
            return self._cells[(class_name, min(near, key=lambda rb: abs(rb - range_bin)))]
        return self._all

    def share(self, class_name: str, range_bin: int, state: float) -> float | None:
        """The bottom's share of the image height for a standardised state (a N(0, 1)
        value: the track's AR(1) bottom-edge state), or None without a fit."""
        q = self.quantiles(class_name, range_bin)
        if q is None:
            return None
        u = 0.5 * (1.0 + math.erf(state / math.sqrt(2.0)))  # the normal CDF
        return float(np.interp(u, self.levels, q))
