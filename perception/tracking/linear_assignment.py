"""Hungarian assignment with the reference's threshold rule, and the matching cascade.

The functions take precomputed cost matrices (built once per frame for all tracks and
detections) but return matches and unmatched lists in exactly the order the reference's
``min_cost_matching`` / ``matching_cascade`` do — that order decides which detection gets
the next track ID.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

from perception.tracking.kalman_filter import CHI2INV95

#: Cost given to pairs ruled out by a gate (the reference's ``INFTY_COST``).
INFTY_COST = 1e5

Match = tuple[int, int]


def min_cost_matching(
    cost: np.ndarray,
    max_distance: float,
    track_indices: Sequence[int],
    detection_indices: Sequence[int],
) -> tuple[list[Match], list[int], list[int]]:
    """Solve one assignment problem.

    Args:
        cost: ``(len(track_indices), len(detection_indices))`` float64 costs; modified in
            place: entries above ``max_distance`` become ``max_distance + 1e-5``.
        max_distance: pairs whose cost exceeds it are never matched.
        track_indices, detection_indices: what rows and columns stand for.

    Returns:
        ``(matches, unmatched_tracks, unmatched_detections)``: matched ``(track, detection)``
        pairs in row order; unassigned rows then rejected rows; unassigned columns (in
        column order) then the columns of rejected pairs (in row order).
    """
    if len(track_indices) == 0 or len(detection_indices) == 0:
        return [], list(track_indices), list(detection_indices)
    over = cost > max_distance
    cost[over] = max_distance + 1e-5
    rows, cols = linear_sum_assignment(cost)
    n_rows, n_cols = cost.shape
    cols_l = cols.tolist()
    # Every row is assigned when rows <= columns (and scipy lists them in order); every
    # column when columns <= rows: then the unassigned lists are empty.
    if len(cols_l) == n_rows:
        rows_l: Sequence[int] = range(n_rows)
        unmatched_tracks = []
    else:
        rows_l = rows.tolist()
        assigned_rows = set(rows_l)
        unmatched_tracks = [t for r, t in enumerate(track_indices) if r not in assigned_rows]
    if len(cols_l) == n_cols:
        unmatched_dets = []
    else:
        assigned_cols = set(cols_l)
        unmatched_dets = [d for c, d in enumerate(detection_indices) if c not in assigned_cols]
    # A pair is rejected when its (clamped) cost exceeds max_distance: exactly the
    # clamped pairs, unless max_distance + 1e-5 rounds back to max_distance.
    clamp = max_distance + 1e-5
    if clamp > max_distance:
        rejected = over[rows, cols].tolist()
    else:
        rejected = (cost[rows, cols] > max_distance).tolist()
    matches: list[Match] = []
    for r, c, bad in zip(rows_l, cols_l, rejected, strict=True):
        if bad:
            unmatched_tracks.append(track_indices[r])
            unmatched_dets.append(detection_indices[c])
        else:
            matches.append((track_indices[r], detection_indices[c]))
    return matches, unmatched_tracks, unmatched_dets


def matching_cascade(
    cost: np.ndarray,
    max_distance: float,
    cascade_depth: int,
    track_indices: Sequence[int],
    time_since_update: Sequence[int],
    detection_indices: Sequence[int],
) -> tuple[list[Match], list[int], list[int]]:
    """Match tracks level by level, the most recently updated first.

    Args:
        cost: ``(len(track_indices), N)`` gated costs of every listed track against every
            detection of the frame (columns are detection indices ``0..N-1``).
        max_distance: admissibility threshold of ``cost``.
        cascade_depth: levels ``1..cascade_depth`` of time since update are tried.
        track_indices: tracks (rows of ``cost``), in the tracker's order.
        time_since_update: frames since each listed track was last updated.
        detection_indices: detections to match, in order.

    Returns:
        ``(matches, unmatched_tracks, unmatched_detections)`` as the reference's cascade,
        unmatched tracks in the reference's (set) order.
    """
    unmatched_dets = list(detection_indices)
    matches: list[Match] = []
    levels = set(time_since_update)
    if (
        len(levels) == 1
        and 1 <= time_since_update[0] <= cascade_depth
        and len(unmatched_dets) == cost.shape[1]
    ):  # one level (typically: every track seen last frame), the whole matrix
        if unmatched_dets:
            matches, _, unmatched_dets = min_cost_matching(
                cost, max_distance, track_indices, unmatched_dets
            )
        if len(matches) == len(track_indices):
            return matches, [], unmatched_dets
        unmatched_tracks = list(set(track_indices) - {k for k, _ in matches})
        return matches, unmatched_tracks, unmatched_dets
    for level in sorted(t for t in levels if 1 <= t <= cascade_depth):
        if not unmatched_dets:
            break
        rows = [r for r, t in enumerate(time_since_update) if t == level]
        if len(rows) == len(cost) and len(unmatched_dets) == cost.shape[1]:
            sub = cost  # the whole matrix, columns in order: clamping it in place is safe
        else:
            sub = cost[rows][:, unmatched_dets]
        matches_l, _, unmatched_dets = min_cost_matching(
            sub, max_distance, [track_indices[r] for r in rows], unmatched_dets
        )
        matches += matches_l
    unmatched_tracks = list(set(track_indices) - {k for k, _ in matches})
    return matches, unmatched_tracks, unmatched_dets


def gate_cost_matrix(
    cost: np.ndarray,
    gating_distance: np.ndarray,
    only_position: bool = False,
    gated_cost: float = INFTY_COST,
) -> np.ndarray:
    """Set ``cost`` to ``gated_cost`` where the squared Mahalanobis distance exceeds the
    χ² 95 % quantile (4 degrees of freedom, or 2 with ``only_position``). In place."""
    threshold = CHI2INV95[2 if only_position else 4]
    cost[gating_distance > threshold] = gated_cost
    return cost
