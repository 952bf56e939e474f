"""Transplanter, GPS and path following."""

from __future__ import annotations

import numpy as np

from paddysim.util.rng import stream
from paddysim.world.gps import RtkGps
from paddysim.world.path import boustrophedon
from paddysim.world.world import World


def test_gps_noise_rate_and_dropouts():
    gps = RtkGps(stream(0, "gps"), sigma=0.02, rate=10.0, dropout=0.2)
    fixes = [gps.update(i * 0.02, np.array([1.0, 2.0]), 0.3) for i in range(50 * 200)]
    got = [f for f in fixes if f is not None]
    # 10 Hz for 200 s = 2000 fixes due, 20 % dropped
    assert 1500 < len(got) < 1700
    err = np.array([f.xy for f in got]) - [1.0, 2.0]
    assert abs(err.std() - 0.02) < 0.002


def test_boustrophedon_rows_and_headland_turns():
    path = boustrophedon(np.array([4.0, 4.0]), 50.0, 1.2, 3)
    assert len(path.pass_start) == 3
    p1 = path.point_at(path.pass_start[1] + 1.0)
    np.testing.assert_allclose(p1, [53.0, 5.2], atol=1e-6)  # second pass runs west
    assert abs(path.heading_at(path.pass_start[1] + 1.0)) > 3.0


def test_cross_track_rms_under_5cm_on_straight_rows(make_scenario):
    scenario = make_scenario({"transplanter": {"speed": 0.7, "start_pass": 2,
                                               "start_along": 2.0, "gps": {"sigma": 0.02}}})
    world = World(scenario, render=False)
    errors = []
    for _ in range(int(45 / world.dt)):
        world.step()
        status = world.status()
        if status.on_straight and world.t > 5.0:
            errors.append(status.cross_track)
    world.close()
    rms = float(np.sqrt(np.mean(np.square(errors))))
    assert len(errors) > 1000
    assert rms < 0.05, rms


def test_headland_turn_reaches_the_next_pass(make_scenario):
    scenario = make_scenario({"transplanter": {"speed": 1.0, "start_pass": 0,
                                               "start_along": 45.0, "row_length": 50.0}})
    world = World(scenario, render=False)
    for _ in range(int(20 / world.dt)):
        world.step()
    status = world.status()
    world.close()
    assert status.s > world.path.pass_start[1] + 5.0
    assert abs(status.cross_track) < 0.15
    assert abs(world.machine.state.y - (4.0 + 1.2)) < 0.15
