"""stop_until_clear: it holds while an obstacle that vanished in the blind zone may still be
there, and goes again once it is seen leaving (again or by dead reckoning)."""

from __future__ import annotations

import numpy as np
import pytest

from paddysim.envs import policies
from paddysim.envs.geometry import FRONT
from paddysim.envs.paddy_avoid import PaddyAvoidEnv


def _obs(rows, speed=0.0, box=(0.4, 0.3, 0.6, 0.8), buffalo=False):
    o = np.zeros((4, 11), np.float32)
    for i, (x, y, vx) in enumerate(rows):
        o[i, :7] = (1, 0, 1, x, y, vx, 0) if buffalo else (1, 1, 0, x, y, vx, 0)
        o[i, 7:] = box
    return {"obstacles": o, "machine": np.array([speed, 0.0, 0.1], np.float32)}


@pytest.fixture(scope="module")
def env():
    e = PaddyAvoidEnv(scenario="head_on_approach")
    yield e
    e.close()


def test_holds_while_an_actor_sits_in_the_blind_zone(env):
    sic, suc = policies.make("stop_if_in_path", env), policies.make("stop_until_clear", env)
    steps = [_obs([(FRONT + 1.5, 0.0, 0.0)]), _obs([(FRONT + 0.8, 0.0, 0.0)])] + \
        [_obs([])] * 100  # it sat down in the blind zone: no more tracks for 10 s
    a = [sic.speed(o) for o in steps]
    b = [suc.speed(o) for o in steps]
    assert a[-1] == pytest.approx(sic.cruise)  # the memoryless rule drives on after 1 s
    assert max(b[2:]) == 0.0 and len(suc.ghosts()) == 1


def test_goes_when_the_ghost_walks_out_of_the_zone(env):
    suc = policies.make("stop_until_clear", env)
    steps = [_obs([(FRONT + 0.8, 0.0, -0.8)])] + [_obs([])] * 120
    v = [suc.speed(o) for o in steps]
    # 0.8 m/s through the front zone and the machine's length (~5.6 s), the 2 s margin,
    # then the 1 s resume delay
    first_go = next(i for i, s in enumerate(v) if s > 0)
    assert 75 <= first_go <= 95
    assert not suc.ghosts()


def test_seen_again_outside_the_lane_releases(env):
    suc = policies.make("stop_until_clear", env)
    steps = [_obs([(FRONT + 0.8, 0.0, 0.0)]), _obs([]), _obs([(FRONT + 0.8, 0.9, 0.0)])] + \
        [_obs([(FRONT + 0.8, y, 0.0)]) for y in np.arange(1.0, 2.6, 0.1)] + \
        [_obs([(FRONT + 0.8, 2.5, 0.0)])] * 12  # it reappears and walks out of the lane
    v = [suc.speed(o) for o in steps]
    assert v[1] == 0.0 and v[-1] == pytest.approx(suc.cruise)


def test_far_track_loss_makes_no_ghost(env):
    suc = policies.make("stop_until_clear", env)
    suc.speed(_obs([(FRONT + 12.0, 0.0, 0.0)]))
    suc.speed(_obs([]))
    assert not suc.ghosts()


def test_a_box_cut_by_the_image_bottom_makes_a_ghost(env):
    # the truncated box's ground position sticks at the image edge's distance: the policy
    # does not trust it and dead-reckons the obstacle with its earlier, smoothed velocity
    suc = policies.make("stop_until_clear", env)
    steps = [_obs([(FRONT + 2.5 - 0.08 * i, 0.0, -0.8)]) for i in range(10)] + \
        [_obs([(FRONT + 1.7, 0.0, 0.0)], box=(0.3, 0.2, 0.7, 1.0))] * 30
    v = [suc.speed(o) for o in steps]
    assert max(v[10:]) == 0.0
    (ghost,) = suc.ghosts()
    assert ghost[2] < -0.5  # it keeps walking towards the machine


def test_the_lane_is_wider_for_a_buffalo(env):
    sic, suc = policies.make("stop_if_in_path", env), policies.make("stop_until_clear", env)
    beside = _obs([(FRONT + 3.0, 2.0, 0.0)], buffalo=True)  # a buffalo's body reaches 1.3 m
    assert suc.speed(beside) == 0.0
    assert sic.speed(beside) == pytest.approx(sic.cruise)
    suc.reset()
    assert suc.speed(_obs([(FRONT + 3.0, 2.0, 0.0)])) > 0.0  # a farmer there is clear


def test_memory_observation_holds_the_ghost():
    env = PaddyAvoidEnv(scenario="head_on_approach", obs="pem", memory=True)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs) and obs["memory"][0] == 0.0
    suc = policies.make("stop_until_clear", env)
    held = []
    for _ in range(250):
        obs, _, term, trunc, _ = env.step(suc(obs))
        assert env.observation_space.contains(obs)
        held.append(obs["memory"][0])
        if term or trunc:
            break
    env.close()
    assert max(held) == 1.0  # the farmer walked into the blind zone and was remembered
    with pytest.raises(Exception, match="memory"):
        PaddyAvoidEnv(scenario="head_on_approach", obs="image", memory=True)
