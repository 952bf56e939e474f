"""Box-edge errors by class and range (the ``box_bias`` part of a version 2 ``pem.json``).

An edge error is the offset of each edge of a track's box from the reference box (the
amodal box: the projection of the whole body, which the sampler's projected cylinder
stands for), divided by the reference's width (x1, x2) or height (y1, y2)::

    e = ((tx1 - gx1) / gw, (ty1 - gy1) / gh, (tx2 - gx2) / gw, (ty2 - gy2) / gh)

So a box whose bottom ends 0.1 image heights above the body's bottom at a range where the
body is 0.5 image heights tall has e[3] = -0.2. The fit keeps, per (class, range bin), the
mean (the bias) and standard deviation of each component and, over all cells, the lag-1
autocorrelation along an object's frames; the sampler draws a standardised AR(1) state
per track and maps it through the cell's mean and spread.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

EDGES = ("x1", "y1", "x2", "y2")
MIN_SAMPLES = 20  # samples a cell needs before it is used (else it backs off)


def edge_errors(ref: list[float] | tuple, box) -> tuple[float, float, float, float]:
    """``box`` (x1, y1, x2, y2 px) against ``ref`` (x1, y1, x2, y2 px) as the four edge
    offsets in units of ``ref``'s width and height (see the module docstring)."""
    gw, gh = max(ref[2] - ref[0], 1e-6), max(ref[3] - ref[1], 1e-6)
    return (float(box[0] - ref[0]) / gw, float(box[1] - ref[1]) / gh,
            float(box[2] - ref[2]) / gw, float(box[3] - ref[3]) / gh)


def _stats(rows: np.ndarray) -> dict:
    return {"samples": len(rows), "mean": [round(float(v), 5) for v in rows.mean(axis=0)],
            "std": [round(float(v), 5) for v in rows.std(axis=0)]}


def fit_edges(samples: list[tuple[str, int, int, tuple | None]]) -> dict:
    """The ``box_bias`` section from ``samples``: (class, range bin, object key, error or
    None), in frame order per object (None marks a frame without an error, which breaks
    the lag-1 pairs). Returns ``{"reference", "edges", "min_samples", "cells": [{class,
    range_bin, samples, mean[4], std[4]}], "classes": {class: {samples, mean, std}},
    "all": {...}, "rho": [4]}``."""
    by_cell: dict[tuple, list] = defaultdict(list)
    by_class: dict[str, list] = defaultdict(list)
    flat: list = []
    for cls, rb, _obj, err in samples:
        if err is None:
            continue
        by_cell[(cls, rb)].append(err)
        by_class[cls].append(err)
        flat.append(err)
    out: dict = {"reference": "amodal_box", "edges": list(EDGES), "min_samples": MIN_SAMPLES,
                 "cells": [], "classes": {}, "all": None, "rho": [0.0] * 4}
    if not flat:
        out["all"] = {"samples": 0, "mean": [0.0] * 4, "std": [0.0] * 4}
        return out
    for (cls, rb), rows in sorted(by_cell.items()):
        s = _stats(np.array(rows, float))
        out["cells"].append({"class": cls, "range_bin": rb, **s})
    out["classes"] = {c: _stats(np.array(r, float)) for c, r in sorted(by_class.items())}
    out["all"] = _stats(np.array(flat, float))
    # lag-1 autocorrelation of the errors standardised by the mean and spread the sampler
    # looks up (backed-off cells included), so the range trend of the bias is not counted
    # as persistence
    table = EdgeTable(out)
    num, den, var, n = np.zeros(4), 0, np.zeros(4), 0
    keyed: dict = defaultdict(list)
    for cls, rb, obj, err in samples:
        if err is None:
            keyed[obj].append(None)
            continue
        mean, std = table.lookup(cls, rb)
        z = (np.array(err) - mean) / np.maximum(std, 1e-6)
        keyed[obj].append(z)
        var += z * z
        n += 1
    for seq in keyed.values():
        for a, b in zip(seq[:-1], seq[1:], strict=True):
            if a is not None and b is not None:
                num += a * b
                den += 1
    if den and n:
        rho = (num / den) / np.maximum(var / n, 1e-12)
        out["rho"] = [round(float(np.clip(v, 0.0, 0.99)), 4) for v in rho]
    return out


class EdgeTable:
    """Look-ups of a ``box_bias`` section: the (mean[4], std[4]) of a (class, range bin),
    backing off to the range bin pooled over classes (sample-weighted), then to the class,
    then to all samples, where a cell has fewer than ``min_samples``."""

    def __init__(self, section: dict) -> None:
        self.min_samples = int(section["min_samples"])
        self.rho = [float(v) for v in section["rho"]]
        self._cells = {(c["class"], c["range_bin"]): c for c in section["cells"]}
        pooled: dict[int, list] = defaultdict(list)
        for c in section["cells"]:
            pooled[c["range_bin"]].append(c)
        self._by_range = {}
        for rb, cells in pooled.items():
            n = sum(c["samples"] for c in cells)
            if n >= self.min_samples:
                mean = sum(np.array(c["mean"]) * c["samples"] for c in cells) / n
                # pooled variance: within-cell spread plus the spread of the cell means
                var = sum((np.array(c["std"]) ** 2 + (np.array(c["mean"]) - mean) ** 2)
                          * c["samples"] for c in cells) / n
                self._by_range[rb] = (mean.tolist(), np.sqrt(var).tolist())
        self._classes = {k: v for k, v in section["classes"].items()
                         if v["samples"] >= self.min_samples}
        self._all = section["all"]
        self._cache: dict[tuple, tuple] = {}

    def lookup(self, class_name: str, range_bin: int) -> tuple[list[float], list[float]]:
        key = (class_name, range_bin)
        hit = self._cache.get(key)
        if hit is None:
            c = self._cells.get(key)
            if c is not None and c["samples"] >= self.min_samples:
                hit = (c["mean"], c["std"])
            elif range_bin in self._by_range:
                hit = self._by_range[range_bin]
            elif class_name in self._classes:
                hit = (self._classes[class_name]["mean"], self._classes[class_name]["std"])
            else:
                hit = (self._all["mean"], self._all["std"])
            hit = ([float(v) for v in hit[0]], [float(v) for v in hit[1]])
            self._cache[key] = hit
        return hit


def undo_offsets(box, offsets) -> tuple[float, float, float, float]:
    """The reference box ``g`` such that ``edge_errors(g, box) == offsets``: where a box
    known to sit at ``offsets`` (x1/w, y1/h, x2/w, y2/h of ``g``) from ``g`` says ``g`` is.
    Used to turn the sampler's projected cylinder into an estimate of the amodal box."""
    c0, c1, c2, c3 = offsets
    w = (box[2] - box[0]) / max(1.0 + c2 - c0, 1e-3)
    h = (box[3] - box[1]) / max(1.0 + c3 - c1, 1e-3)
    return (box[0] - c0 * w, box[1] - c1 * h, box[0] - c0 * w + w, box[1] - c1 * h + h)


MAX_GEOMETRY_OFFSET = 0.5  # |offset| beyond this: a degenerate projection, not used


class GeometryTable:
    """Look-ups of a ``geometry`` section (``paddysim pem visibility-check``): the mean
    edge offsets of the sampler's projected cylinder from the amodal box per (class, range
    bin); a bin without ``min_samples`` (or with an offset over ``MAX_GEOMETRY_OFFSET``:
    next to the camera the projections degenerate) takes the class's nearest bin that has
    them (offsets 0 for a class without any). Bins before ``first_bin`` (the blind zone,
    where the real stack keeps no track) get no correction, so a box there still reaches
    the image's bottom edge as the real one does."""

    def __init__(self, section: dict, first_bin: int = 0) -> None:
        need = int(section.get("min_samples", 10))
        self.first_bin = first_bin
        self._by_class: dict[str, dict[int, list[float]]] = defaultdict(dict)
        for c in section["cells"]:
            if c["samples"] >= need and int(c["range_bin"]) >= first_bin and \
                    max(abs(float(v)) for v in c["mean"]) <= MAX_GEOMETRY_OFFSET:
                self._by_class[c["class"]][int(c["range_bin"])] = [float(v) for v in c["mean"]]
        self._cache: dict[tuple, list[float]] = {}

    def lookup(self, class_name: str, range_bin: int) -> list[float]:
        key = (class_name, range_bin)
        hit = self._cache.get(key)
        if hit is None:
            cells = self._by_class.get(class_name)
            if not cells or range_bin < self.first_bin:
                hit = [0.0] * 4
            else:
                hit = cells[min(cells, key=lambda b: (abs(b - range_bin), b))]
            self._cache[key] = hit
        return hit
