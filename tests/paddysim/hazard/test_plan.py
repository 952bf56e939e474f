"""Trials and their packing into scenes: seeded, centred, in view, never overlapping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from paddysim.envs.geometry import FRONT
from paddysim.hazard.grid import Grid
from paddysim.hazard.plan import Settings, draw_trials, pack, predicted_boxes, snap_lateral
from paddysim.hazard.targets import TARGETS, parse_targets
from paddysim.sensors.camera import CameraConfig
from perception.errors import InputError


def _settings(**kw) -> Settings:
    base = dict(grid=Grid((0.0, 20.0), (-6.0, 6.0), 1.0),
                targets=parse_targets("farmer_standing,farmer_walking,buffalo_standing"),
                trials=3)
    return Settings(**{**base, **kw})


def test_snap_lateral_onto_rows_and_between_them():
    # rows lie at odd multiples of 0.15 m (pass centre ± 0.15, ± 0.45), gaps at even ones
    assert snap_lateral(0.1, "row") == pytest.approx(0.15)
    assert snap_lateral(-0.5, "row") == pytest.approx(-0.45)
    assert snap_lateral(0.2, "between") == pytest.approx(0.3)
    assert snap_lateral(-0.1, "between") == pytest.approx(0.0)
    assert snap_lateral(0.123, "free") == 0.123


def test_trials_are_seeded_and_stay_in_their_cell():
    s = _settings()
    a, b = draw_trials(s, 10.0), draw_trials(s, 10.0)
    assert a == b and len(a) == 3 * 20 * 12 * 3
    assert draw_trials(_settings(seed=1), 10.0) != a
    for t in a:
        cx, cy = s.grid.centre(*t.cell)
        target = s.targets[t.target]
        x, y = t.x - FRONT, t.y
        if target.moving:  # the cell point is the middle of the path: (frames - 1) / rate
            half = 0.5 * target.speed * 0.2
            x += half * math.cos(t.heading)
            y += half * math.sin(t.heading)
            assert abs(abs(t.heading) - math.pi / 2) <= 0.35 + 1e-9  # across the lane
        assert abs(x - cx) <= 0.3 + 1e-9 and abs(y - cy) <= 0.3 + 1e-9


def test_unknown_targets_are_refused():
    with pytest.raises(InputError, match="not a target"):
        parse_targets("farmer_standing,dog")
    with pytest.raises(InputError, match="twice"):
        parse_targets("farmer_standing,farmer_standing")
    assert [t.name for t in parse_targets(" buffalo_walking ")] == ["buffalo_walking"]


def test_boxes_outside_the_view_are_not_rendered():
    s = _settings(targets=(TARGETS["farmer_standing"],), trials=1)
    cam = CameraConfig()
    trials = draw_trials(s, cam.rate)
    boxes = predicted_boxes(trials, s.targets, cam, s.frames, s.jitter_deg)
    by_cell = {t.cell: boxes[t.index] for t in trials}
    # 0.5 m ahead of the front and 5.5 m to the side: far outside the 62° view
    assert np.isnan(by_cell[(0, 11)]).all()
    # 10.5 m ahead on the centre line: a box about the image's centre column
    box = by_cell[(10, 6)]
    assert box[0] < 320 < box[2] and 0 < box[1] < box[3]


def test_packed_scenes_never_overlap_and_respect_the_pool():
    s = _settings(pool=(4, 2), max_per_scene=5)
    cam = CameraConfig()
    trials = draw_trials(s, cam.rate)
    boxes = predicted_boxes(trials, s.targets, cam, s.frames, s.jitter_deg)
    scenes = pack(trials, boxes, s.targets, s)
    placed = sorted(n for sc in scenes for n in sc.trials)
    assert placed == [n for n in range(len(trials)) if not np.isnan(boxes[n, 0])]
    for sc in scenes:
        b = boxes[sc.trials]
        kinds = [s.targets[trials[n].target].kind for n in sc.trials]
        assert len(sc.trials) <= 5 and kinds.count("farmer") <= 4 and kinds.count("buffalo") <= 2
        for i in range(len(b)):
            for j in range(i + 1, len(b)):
                apart = b[i, 2] <= b[j, 0] or b[j, 2] <= b[i, 0] or \
                    b[i, 3] <= b[j, 1] or b[j, 3] <= b[i, 1]
                assert apart, (sc.index, sc.trials[i], sc.trials[j])
    # the same trials pack the same way
    assert [sc.trials for sc in pack(trials, boxes, s.targets, s)] == [sc.trials for sc in scenes]
