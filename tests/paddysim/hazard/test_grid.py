"""The detection-area grid, its zones and zone scores, on hand-worked cases."""

from __future__ import annotations

import numpy as np
import pytest

from paddysim.hazard.grid import Grid, StopZone, band, stopping_distance, zone_scores
from perception.errors import InputError


def test_default_grid_cells_and_centres():
    g = Grid()
    assert g.shape == (30, 16) and g.size == 480
    assert g.centre(0, 0) == (0.5, -7.5)
    assert g.centre(29, 15) == (29.5, 7.5)
    assert g.cells()[:2] == [(0, 0), (0, 1)]  # near row first, right to left
    assert list(Grid((2.0, 4.0), (-1.0, 1.0), 0.5).x_edges()) == [2.0, 2.5, 3.0, 3.5, 4.0]


def test_lane_and_stop_zone_membership():
    g = Grid()
    # columns start at y = -8 + j: a cell overlapping |y| <= 1.5 by a positive width
    assert [j for j in range(16) if g.in_lane(j, 1.5)] == [6, 7, 8, 9]
    assert [j for j in range(16) if g.in_lane(j, 1.0)] == [7, 8]  # edges touching: out
    zone = StopZone(stopping_distance(0.7, 1.0, 0.5))  # 0.7 + 0.49 = 1.19 m
    assert zone.length == pytest.approx(1.19)
    cells = [(i, j) for i, j in g.cells() if g.in_stop_zone(i, j, zone)]
    assert cells == [(0, 6), (0, 7), (0, 8), (0, 9), (1, 6), (1, 7), (1, 8), (1, 9)]
    assert sum(g.in_stop_zone(i, j, StopZone(6.0)) for i, j in g.cells()) == 24


def test_stopping_distance_and_bad_values():
    assert stopping_distance(1.0, 0.5, 2.0) == pytest.approx(0.5 + 0.25)
    assert stopping_distance(0.0, 1.0, 1.0) == 0.0
    with pytest.raises(InputError):
        stopping_distance(1.0, 1.0, 0.0)


@pytest.mark.parametrize("ahead, lateral, cell, word", [
    ((5.0, 5.0), (-1.0, 1.0), 1.0, "--ahead"),
    ((-1.0, 5.0), (-1.0, 1.0), 1.0, "--ahead"),
    ((0.0, 5.0), (1.0, -1.0), 1.0, "--lateral"),
    ((0.0, 5.0), (-1.0, 1.0), 0.7, "whole number"),
    ((0.0, 5.0), (-1.0, 1.0), 0.0, "--cell"),
])
def test_bad_grids_are_refused(ahead, lateral, cell, word):
    with pytest.raises(InputError, match=word):
        Grid(ahead, lateral, cell)


def test_band_is_the_first_run():
    assert band([False, True, True, False, True]) == (1, 2)
    assert band([True]) == (0, 0)
    assert band([False, False]) is None


def test_zone_scores_by_hand():
    # 4 rows x 4 columns of 1 m, lane |y| <= 1: columns 1 and 2; stop zone 2 m: rows 0, 1
    g = Grid((0.0, 4.0), (-2.0, 2.0), 1.0)
    zone = StopZone(2.0, half_width=1.0)
    trials = np.full((4, 4), 20)
    detected = np.array([[0, 0, 20, 0], [0, 20, 20, 0], [0, 19, 20, 0], [0, 20, 20, 0]])
    # confirmed: row 0 fails (blind), rows 1-2 pass (19/20 = 0.95 is enough), row 3 fails
    confirmed = np.array([[0, 0, 0, 0], [0, 20, 20, 0], [0, 19, 20, 0], [0, 18, 20, 0]])
    lower = np.zeros((4, 4))
    lower[1, 1] = lower[1, 2] = 0.995  # two of the zone's four cells reach 0.99
    s = zone_scores(g, zone, detected, confirmed, trials, lower)
    assert s["stop_zone_cells"] == 4 and s["stop_zone_covered"] == 2
    assert s["stop_zone_coverage"] == 0.5
    assert s["confirmed_95"] == {"from_m": 1.0, "to_m": 3.0}
    assert s["lane_detection_p"] == round((20 + 40 + 39 + 40) / 160, 4)
    none = zone_scores(g, zone, detected * 0, confirmed * 0, trials, lower * 0)
    assert none["confirmed_95"] is None and none["stop_zone_coverage"] == 0.0
