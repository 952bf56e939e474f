"""Yielding actors (``yield: true``): they never walk into the machine's footprint, they get
round it, and actors without the option keep walking through it as before."""

from __future__ import annotations

import numpy as np
import pytest

from paddysim.envs.geometry import FRONT, HALF_WIDTH, REAR, to_machine
from paddysim.scenario import Scenario
from paddysim.scenario.schema import validate
from paddysim.world import yielding
from paddysim.world.world import World
from perception.errors import InputError


def _scenario(actor: dict) -> Scenario:
    raw = {"seed": 3, "transplanter": {"speed": 0.0, "start_pass": 8, "start_along": 6.0},
           "actors": [actor]}
    return Scenario("yield-test", "yield-test", validate(raw, "yield-test", {}))


def _walk(yield_: bool, goal=(-5.0, 0.0), start=(8.0, 0.1), kind="farmer", seconds=30.0):
    actor = {"kind": kind, "start": list(start), "heading": 180,
             "script": [{"walk_to": list(goal), "speed": 0.9}], "yield": yield_}
    world = World(_scenario(actor), render=False, use_egl=False)
    a = world.actors[0]
    inside, ahead = [], []
    try:
        for _ in range(int(seconds / world.dt)):
            world.step(0.0)  # the machine stands still
            st = world.machine.state
            x, y = to_machine(a.motion.xy, st.xy, st.yaw)[0]
            inside.append(REAR - a.radius < x < FRONT + a.radius
                          and abs(y) < HALF_WIDTH + a.radius)
            ahead.append(x)
        return np.array(inside), np.array(ahead), a
    finally:
        world.close()


def test_default_actor_walks_through_a_standing_machine():
    inside, _, a = _walk(False)
    assert inside.any()
    assert a.motion.done


@pytest.mark.parametrize("start", [(8.0, 0.0), (8.0, 0.4), (8.0, -0.3)])
def test_yielding_farmer_never_enters_the_footprint_and_gets_round(start):
    inside, ahead, a = _walk(True, start=start)
    assert not inside.any()
    assert ahead[-1] < REAR  # it stepped round the machine and reached the far side
    assert a.motion.done


def test_yielding_buffalo_keeps_out_too():
    inside, _, _ = _walk(True, kind="buffalo", start=(10.0, 0.2), goal=(-8.0, 0.2), seconds=45)
    assert not inside.any()


def test_corrected_step_slides_along_a_side_face():
    box = yielding.keep_out(0.45)
    rear, front, half = box
    # beside the machine, heading diagonally inwards: the inward part is removed
    dx, dy = yielding.corrected_step(0.0, half + 0.005, -0.02, -0.02, box)
    assert dx == pytest.approx(-0.02) and dy == 0.0
    # straight at the front face: sideways, away from the centre line, at walking speed
    dx, dy = yielding.corrected_step(front + 0.01, 0.2, -0.02, 0.0, box)
    assert dx == 0.0 and dy == pytest.approx(0.02)


def test_yield_must_be_a_boolean():
    with pytest.raises(InputError, match=r"actors\[0\]\.yield"):
        validate({"actors": [{"kind": "farmer", "start": [1, 2], "yield": "yes"}]}, "f.yaml", {})
