"""Path projection: the fast descent finds what the exhaustive window search finds."""

from __future__ import annotations

import numpy as np

from paddysim.world.path import boustrophedon


def test_descent_equals_window_search_near_the_path() -> None:
    path = boustrophedon(np.array([4.0, 4.0]), 20.0, 1.2, 3)
    rng = np.random.default_rng(0)
    for _ in range(400):
        s_true = float(rng.uniform(0.5, path.length - 0.5))
        base = path.point_at(s_true)
        h = path.heading_at(s_true)
        offset = float(rng.uniform(-0.25, 0.25))  # within the descent's trusted band
        xy = base + offset * np.array([-np.sin(h), np.cos(h)])
        hint = s_true + float(rng.uniform(-0.5, 0.5))
        s_fast, cross_fast = path.project(xy, hint)
        s_full, cross_full = path._project_window(float(xy[0]), float(xy[1]), hint, 3.0)
        assert s_fast == s_full and cross_fast == cross_full
        assert abs(cross_fast - offset) < 0.02  # the polyline bends within 2 cm of a turn


def test_straight_row_sign_and_far_points_use_the_window() -> None:
    path = boustrophedon(np.array([0.0, 0.0]), 20.0, 1.2, 2)
    s, cross = path.project(np.array([5.0, 0.1]), 5.0)  # first row runs along +x
    assert abs(s - 5.0) < 1e-9 and abs(cross - 0.1) < 1e-9  # + = left of the path
    s, cross = path.project(np.array([5.0, -0.1]), 4.0)
    assert abs(s - 5.0) < 1e-9 and abs(cross + 0.1) < 1e-9
    # 0.8 m to the left (an avoidance offset): the window search answers
    s, cross = path.project(np.array([7.0, 0.8]), 6.0)
    assert abs(s - 7.0) < 1e-9 and abs(cross - 0.8) < 1e-9
