"""Synthetic MOTChallenge sequences for the metric tests (seeded, so every run is the same)."""

from __future__ import annotations

import numpy as np
import pytest


def make_sequence(seed: int, num_frames: int = 60, max_objects: int = 8, miss: float = 0.15,
                  fp_rate: float = 0.6, switch_rate: float = 0.02, noise: float = 0.12,
                  visibility: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Random ground truth and tracker rows, MOTChallenge layout.

    Objects live for random spans and random-walk in a 640x480 image; the tracker sees each
    with probability ``1 - miss``, with box noise (``noise`` x box size, so IoUs spread from
    about 0.2 to 1), swaps or renews ids at rate ``switch_rate`` per object-frame, and adds
    about ``fp_rate`` false boxes a frame, some of them persistent false tracks.

    Returns:
        gt: ``(G, 9)`` ``frame, id, x, y, w, h, active=1, class, visibility``;
        tracks: ``(T, 10)`` ``frame, id, x, y, w, h, 1, -1, -1, -1``.
    """
    rng = np.random.default_rng(seed)
    n_obj = int(rng.integers(1, max_objects + 1))
    gt_rows, tr_rows = [], []
    next_track = 100
    track_of = {}
    for k in range(n_obj):
        start = int(rng.integers(1, num_frames))
        end = int(rng.integers(start, num_frames + 1))
        wh = rng.uniform([15, 30], [80, 160])
        xy = rng.uniform([0, 0], [560, 320])
        cls = int(rng.integers(1, 3))
        track_of[k] = int(rng.integers(1, 50))
        vel = rng.normal(0, 4, 2)
        for f in range(start, end + 1):
            xy = xy + vel + rng.normal(0, 1.5, 2)
            vis = float(rng.uniform(0, 1)) if visibility else 1.0
            gt_rows.append([f, k + 1, *xy, *wh, 1, cls, vis])
    gt = np.array(gt_rows, dtype=float).reshape(-1, 9)
    gt = gt[np.lexsort((gt[:, 1], gt[:, 0]))]
    persistent = [(int(rng.integers(200, 300)), rng.uniform([0, 0], [560, 320]))
                  for _ in range(int(rng.integers(0, 3)))]
    for f in range(1, num_frames + 1):
        ids_now = set()
        for row in gt[gt[:, 0] == f]:
            k = int(row[1]) - 1
            if rng.random() < switch_rate:
                if rng.random() < 0.5 or n_obj < 2:
                    next_track += 1
                    track_of[k] = next_track
                else:
                    j = int(rng.integers(0, n_obj))
                    track_of[k], track_of[j] = track_of[j], track_of[k]
            if rng.random() < miss:
                continue
            tid = track_of[k]
            if tid in ids_now:
                continue
            ids_now.add(tid)
            w, h = row[4:6]
            box = row[2:6] + rng.normal(0, noise, 4) * np.array([w, h, w, h])
            box[2:] = np.maximum(box[2:], 2.0)
            tr_rows.append([f, tid, *box, 1, -1, -1, -1])
        for _ in range(int(rng.poisson(fp_rate))):
            tid = int(rng.integers(1000, 1100))
            if tid not in ids_now:
                ids_now.add(tid)
                tr_rows.append([f, tid, *rng.uniform([0, 0, 10, 20], [600, 400, 90, 170]),
                                1, -1, -1, -1])
        for tid, xy in persistent:
            if rng.random() < 0.7 and tid not in ids_now:
                tr_rows.append([f, tid, *xy, 40, 80, 1, -1, -1, -1])
    tracks = np.array(tr_rows, dtype=float).reshape(-1, 10)
    return gt, tracks


@pytest.fixture
def synth():
    """The :func:`make_sequence` generator."""
    return make_sequence
