"""The trigger figure: one crossing triggered at 6 m (``distance_to_machine: {lt: 6}``)
gives the same geometry at two machine speeds — the farmer starts at different times, at
the same distance from the machine to within one world step's travel."""

from __future__ import annotations

import math

import numpy as np

from paddysim.envs.geometry import FRONT, HALF_WIDTH, REAR, to_machine
from paddysim.scenario import Scenario
from paddysim.scenario.schema import validate
from paddysim.world.world import World

TRIGGER_M = 6.0


def _scenario(speed: float) -> Scenario:
    raw = {"seed": 5, "transplanter": {"speed": speed, "start_pass": 8, "start_along": 6.0},
           "actors": [{"kind": "farmer", "start": [14.0, -4.0], "heading": 90, "script": [
               {"walk_to": [14.0, 4.0], "speed": 0.9,
                "when": {"distance_to_machine": {"lt": TRIGGER_M}}},
               {"pause": 1.0}]}]}
    return Scenario("trigger-test", "trigger-test", validate(raw, "trigger-test", {}))


def _footprint_distance(ahead: float, left: float) -> float:
    """The actor root's distance (m) to the machine's footprint box, measured here apart
    from the code under test."""
    dx = max(REAR - ahead, 0.0, ahead - FRONT)
    dy = max(abs(left) - HALF_WIDTH, 0.0)
    return math.hypot(dx, dy)


def _trigger(speed: float, seconds: float = 30.0) -> tuple[float, float, np.ndarray, list]:
    """(start time s, distance at the trigger m, machine-frame position at the trigger,
    the actor's (x, y) at every step) for a machine driving at ``speed`` m/s."""
    world = World(_scenario(speed), render=False, use_egl=False)
    try:
        motion = world.actors[0].motion
        start = tuple(motion.xy)
        trace, found = [], None
        for _ in range(int(seconds / world.dt)):
            world.step()
            trace.append((motion.x, motion.y))
            st = world.machine.state
            ahead, left = to_machine(motion.xy, st.xy, st.yaw)[0]
            if found is None and (motion.x, motion.y) != start:
                # it moved during this step: the condition held on the machine's pose
                # after this step's move, before the actor's
                x, y = world.to_field([14.0, -4.0])
                a0, l0 = to_machine(np.array([x, y]), st.xy, st.yaw)[0]
                found = (world.t, _footprint_distance(a0, l0), np.array([a0, l0]))
            if found is None:
                assert _footprint_distance(ahead, left) >= TRIGGER_M  # waiting, in place
                assert motion.posture == "stand" and motion.speed == 0.0
        assert found is not None and motion.done
        return (*found, trace)
    finally:
        world.close()


def test_same_crossing_at_two_speeds_triggers_at_the_same_distance():
    slow_t, slow_d, slow_at, slow_trace = _trigger(0.5)
    fast_t, fast_d, fast_at, _ = _trigger(0.9)
    dt = 0.02  # the scenario's time step
    assert slow_t > fast_t + 3.0  # the start times differ ...
    for d, v in ((slow_d, 0.5), (fast_d, 0.9)):  # ... each just inside 6 m ...
        assert TRIGGER_M - v * dt * 1.1 <= d < TRIGGER_M
    assert abs(slow_d - fast_d) <= 0.9 * dt  # ... and the geometry does not
    # where it stands seen from the machine: the same to a decimetre (the machine's
    # heading wanders with its seeded slip, differently at the two speeds)
    assert np.abs(slow_at - fast_at).max() <= 0.1
    # same seed, same trajectory
    assert _trigger(0.5)[3] == slow_trace
