"""One-to-one matching of ground-truth boxes to detections (or tracks) on an IoU matrix.

The one GT ↔ detection matcher of the project: the detection metrics, the dataset's miss
analysis and the perception-error model's fit all call :func:`match_boxes`, choosing

- ``method="hungarian"``: the assignment maximising the summed IoU (scipy's
  ``linear_sum_assignment``), with ``gate="before"`` (pairs under ``min_iou`` are removed
  first, so they cannot steer the assignment; TrackEval's way) or ``gate="after"`` (the
  assignment is made on every pair, then pairs under ``min_iou`` are dropped);
- ``method="greedy"``: pairs taken highest IoU first (stable order on ties: row-major),
  each row and column at most once, until the IoU falls under ``min_iou``.

A pair is kept when its IoU is at least ``min_iou`` and above machine epsilon (a pair that
does not overlap never matches); ``min_iou=None`` keeps every pair of the assignment,
however small its IoU.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from perception.boxes import EPS
from perception.errors import InputError

METHODS = ("hungarian", "greedy")
GATES = ("before", "after")


def match_boxes(iou: np.ndarray, min_iou: float | None, method: str = "hungarian",
                gate: str = "before") -> tuple[np.ndarray, np.ndarray]:
    """Matched pairs of an ``(N, M)`` IoU matrix (rows: GT, columns: detections).

    Args:
        iou: ``(N, M)`` float IoU in ``[0, 1]``.
        min_iou: the least IoU of a kept pair, or ``None`` to keep every assigned pair.
        method: ``"hungarian"`` or ``"greedy"`` (see the module doc).
        gate: ``"before"`` or ``"after"``; used by ``"hungarian"`` only.

    Returns:
        ``(rows, cols)``: two ``(K,)`` int64 arrays of matched indices, in increasing row
        order for ``"hungarian"`` and in the order taken for ``"greedy"``.
    """
    if method not in METHODS:
        raise InputError(f"match method = {method!r}: must be one of {', '.join(METHODS)}.")
    if gate not in GATES:
        raise InputError(f"match gate = {gate!r}: must be one of {', '.join(GATES)}.")
    iou = np.asarray(iou, dtype=float)
    empty = np.zeros(0, dtype=np.int64)
    if iou.ndim != 2 or iou.size == 0:
        return empty, empty.copy()
    if method == "greedy":
        return _greedy(iou, min_iou)
    if min_iou is None:
        rows, cols = linear_sum_assignment(-iou)
        return rows.astype(np.int64), cols.astype(np.int64)
    if gate == "before":
        gated = np.where(iou >= min_iou, iou, 0.0)
        rows, cols = linear_sum_assignment(-gated)
        ok = gated[rows, cols] > EPS
    else:
        rows, cols = linear_sum_assignment(-iou)
        picked = iou[rows, cols]
        ok = (picked >= min_iou) & (picked > EPS)
    return rows[ok].astype(np.int64), cols[ok].astype(np.int64)


def _greedy(iou: np.ndarray, min_iou: float | None) -> tuple[np.ndarray, np.ndarray]:
    n_cols = iou.shape[1]
    free_r, free_c = np.ones(iou.shape[0], bool), np.ones(n_cols, bool)
    rows: list[int] = []
    cols: list[int] = []
    for flat in np.argsort(-iou, axis=None, kind="stable"):
        r, c = divmod(int(flat), n_cols)
        value = iou[r, c]
        if min_iou is not None and (value < min_iou or value <= EPS):
            break
        if free_r[r] and free_c[c]:
            rows.append(r)
            cols.append(c)
            free_r[r] = free_c[c] = False
    return np.array(rows, dtype=np.int64), np.array(cols, dtype=np.int64)


def match_map(iou: np.ndarray, min_iou: float | None, method: str = "hungarian",
              gate: str = "before") -> dict[int, int]:
    """:func:`match_boxes` as a ``{row: column}`` dict."""
    rows, cols = match_boxes(iou, min_iou, method, gate)
    return dict(zip(rows.tolist(), cols.tolist(), strict=True))
