"""The gap between the bodies, and what counts as a collision, a contact with a stopped
machine and a near miss: the world's closest points against geometry computed here by
hand, the env's ``info`` and the evaluation's counts on scripted encounters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from paddysim.envs import evaluate, policies
from paddysim.envs.config import merge
from paddysim.envs.paddy_avoid import PaddyAvoidEnv
from paddysim.envs.reward import (
    in_contact,
    is_collision,
    is_contact_while_driving_away,
    is_contact_while_stopped,
    is_near_miss,
)
from paddysim.world import buffalo, farmer
from paddysim.world import world as world_module
from paddysim.world.world import World

STANDING = {"transplanter": {"speed": 0.0, "start_pass": 6, "start_along": 10.0}}


def _actor(kind: str, ahead: float, left: float, heading: float, **extra) -> dict:
    size = {"height": 1.7} if kind == "farmer" else {}
    return {"kind": kind, "start": [ahead, left], "heading": heading, **size, **extra}


# --- geometry computed here: exact point-to-part distances, dense actor surfaces --------
def _directions(n: int) -> np.ndarray:
    """n unit vectors (n, 3) spread evenly over the sphere (a Fibonacci lattice)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def _surface(part, centre: np.ndarray, rot: np.ndarray, n: int = 6000) -> np.ndarray:
    """Points (N, 3) on the true (untessellated) surface of an actor's part in the world."""
    u = _directions(n)
    if part.kind == "ellipsoid":
        local = u * np.asarray(part.size)
    elif part.kind == "capsule":
        radius, length = part.size
        caps = u * radius + np.outer(np.sign(u[:, 2]), [0.0, 0.0, length / 2])
        phi = np.linspace(0.0, 2 * math.pi, 120, endpoint=False)
        zs = np.linspace(-length / 2, length / 2, 40)
        pp, zz = np.meshgrid(phi, zs)
        side = np.stack([radius * np.cos(pp).ravel(), radius * np.sin(pp).ravel(),
                         zz.ravel()], axis=1)
        local = np.concatenate([caps, side])
    else:
        raise AssertionError(f"no surface sampler for a {part.kind}")
    return local @ rot.T + centre


def _to_machine_part(points: np.ndarray, part, centre: np.ndarray, rot: np.ndarray
                     ) -> np.ndarray:
    """Exact distance (N,) from points to one solid machine part (0 inside it)."""
    q = (points - centre) @ rot  # the part's frame
    if part.kind == "box":
        return np.linalg.norm(np.maximum(np.abs(q) - np.asarray(part.size), 0.0), axis=1)
    assert part.kind == "capsule", part.kind
    radius, length = part.size
    axis = np.zeros_like(q)
    axis[:, 2] = np.clip(q[:, 2], -length / 2, length / 2)
    return np.maximum(np.linalg.norm(q - axis, axis=1) - radius, 0.0)


def _hand_gap(world: World, index: int) -> float:
    """The machine-to-actor gap from the parts' shapes and poses, without PyBullet."""
    mb, ab = world.machine_body, world.actors[index].body
    best = math.inf
    for j in ab.solid_parts.tolist():
        pts = _surface(ab.parts[j], ab.world_pos[j], ab.world_rot[j])
        for i in mb.solid_parts.tolist():
            d = _to_machine_part(pts, mb.parts[i], mb.world_pos[i], mb.world_rot[i])
            best = min(best, float(d.min()))
    return best


def test_body_gap_matches_the_parts_geometry(make_scenario):
    # farmers ahead (facing the machine), ahead-left, beside its rear wheel and behind its
    # float; a buffalo end-on (its long body towards the hood) and one broadside
    actors = [_actor("farmer", 3.0, 0.0, 180), _actor("farmer", 2.6, 1.4, 90),
              _actor("farmer", 0.0, 1.9, 0), _actor("farmer", -2.2, 0.3, 0),
              _actor("buffalo", 4.2, 0.0, 0), _actor("buffalo", 3.4, 0.0, 90)]
    with World(make_scenario({**STANDING, "actors": actors}), render=False,
               use_egl=False) as world:
        got = world.min_distances(query_radius=3.0)  # poses every solid part
        want = [_hand_gap(world, i) for i in range(len(actors))]
    assert all(0.2 < w < 2.5 for w in want), want  # each one inside the exact range
    # the drawn ellipsoids are 14-sided hulls of the true ones: a centimetre or two
    np.testing.assert_allclose(got, want, atol=0.03)


def test_buffalo_end_on_is_measured_to_its_body_not_to_a_ball(make_scenario):
    # the body, 1.9 k long, ends 0.95 k behind its centre: a ball of its smallest semi-axis
    # (0.36 k) would leave the gap 0.59 k (about 0.55 m) too wide
    with World(make_scenario({**STANDING, "actors": [_actor("buffalo", 4.2, 0.0, 0)]}),
               render=False, use_egl=False) as world:
        gap = world.min_distances(query_radius=3.0)[0]
        body = world.actors[0].body
        i = [p.name for p in body.parts].index("body")
        semi_x = body.parts[i].size[0]
        centre = body.world_pos[i][0] - world.machine.state.x  # m ahead of the rear axle
        hood, front = 1.3 + 0.35, 1.72 + 0.05  # hood face; camera face, the frontmost
        # the body's rear apex sits above the hood (z ~ 1.0 m): the gap to the hood's
        # top-front edge, or less to the crossbar and camera above it
        assert gap <= centre - semi_x - hood + 0.03
        assert gap == pytest.approx(_hand_gap(world, 0), abs=0.03)
        # a ball of the smallest semi-axis is at least this far from every machine point
        ball = centre - body.parts[i].size[2] - front
        assert gap < ball - 0.4


def test_overlapping_bodies_have_zero_gap_and_far_ones_a_lower_bound(make_scenario):
    actors = [_actor("farmer", 1.0, 0.0, 90),  # standing in the machine
              *(_actor(kind, r * math.cos(a), r * math.sin(a), 30)
                for kind, r, a in [("farmer", 6.0, 0.2), ("farmer", 7.5, 2.4),
                                   ("farmer", 5.0, -1.6), ("buffalo", 8.0, 0.9),
                                   ("buffalo", 6.5, 3.1)])]
    with World(make_scenario({**STANDING, "actors": actors}), render=False,
               use_egl=False) as world:
        cheap = world.min_distances(query_radius=0.5)
        exact = world.min_distances(query_radius=12.0)
    assert cheap[0] == 0.0 and exact[0] == 0.0
    assert np.all(cheap[1:] <= exact[1:] + 1e-9)  # never more than the true gap
    assert np.all(cheap[1:] > exact[1:] - 2.0)  # and not uselessly small
    assert np.all(exact[1:] > 2.0)


@pytest.mark.parametrize("kind, heights", [("farmer", (1.5, 1.85)), ("buffalo", (1.3, 1.5))])
def test_reach_bounds_every_posture(make_scenario, kind, heights):
    key = "height" if kind == "farmer" else "shoulder"
    actors = [{"kind": kind, "start": [8.0 + 4 * i, 0.0], key: h}
              for i, h in enumerate(heights)]
    with World(make_scenario({**STANDING, "actors": actors}), render=False,
               use_egl=False) as world:
        for actor in world.actors:
            postures = [farmer.gait_angles(ph) for ph in np.linspace(0, 2 * np.pi, 24)] \
                if kind == "farmer" else []
            postures += list((farmer if kind == "farmer" else buffalo).POSTURES.values())
            reach = 0.0
            for q in postures:
                for phase in np.linspace(0, 2 * np.pi, 8 if kind == "buffalo" else 1):
                    actor.q, actor.phase = q, phase
                    pos, rot = actor.part_poses()
                    for j in actor.body.solid_parts.tolist():
                        pts = _surface(actor.body.parts[j], pos[j], rot[j], n=400)
                        reach = max(reach, float(np.hypot(pts[:, 0], pts[:, 1]).max()))
            assert 0.5 * world_module._reach(actor) < reach <= world_module._reach(actor)


# --- what counts -------------------------------------------------------------------------
def test_contact_collision_and_near_miss_rules():
    cfg = merge(None)  # safety radius 0.2 m, min speed 0.05 m/s, near miss 1.0 m
    d, ahead = np.array([0.2, 0.5]), np.array([1.0, 1.0])
    assert in_contact(d, cfg).tolist() == [True, False]  # at the radius is contact
    assert is_collision(d, ahead, 0.05, cfg)
    assert not is_collision(d, ahead, 0.049, cfg)  # a stopped machine collides with nobody
    assert not is_collision(d, np.array([-0.1, 1.0]), 0.7, cfg)  # left behind it
    assert is_contact_while_stopped(d, 0.0, cfg)
    assert not is_contact_while_stopped(d, 0.7, cfg)
    assert not is_contact_while_stopped(np.array([0.21]), 0.0, cfg)
    behind = np.array([-0.3, 1.0])
    assert is_contact_while_driving_away(d, behind, 0.7, cfg)
    assert not is_contact_while_driving_away(d, behind, 0.0, cfg)  # stopped: the rule above
    assert not is_contact_while_driving_away(d, ahead, 0.7, cfg)  # that one is a collision
    assert is_near_miss(0.6, 0.3, False, cfg)
    assert not is_near_miss(0.6, 0.0, False, cfg)  # closeness to a stopped machine
    assert not is_near_miss(0.1, 0.3, True, cfg)  # touching while moving is no miss
    assert not is_near_miss(1.0, 0.3, False, cfg)  # strictly closer


def _episode(**kw) -> dict:
    base = {"collision": False, "reached_goal": True, "time_s": 30.0, "min_distance_m": 3.0,
            "min_distance_moving_m": 3.0, "contact_while_stopped": False,
            "contact_while_driving_away": False, "contact": False, "return": 10.0}
    return {**base, **kw}


def test_summary_counts_contacts_while_stopped_apart_from_near_misses():
    episodes = [
        _episode(min_distance_m=0.0, min_distance_moving_m=2.4, contact_while_stopped=True,
                 contact=True),  # walked into the stopped machine: no near miss
        _episode(min_distance_m=0.0, min_distance_moving_m=0.6, contact_while_stopped=True,
                 contact=True),  # crept within 0.6 m, stopped, then walked into: both
        _episode(min_distance_m=0.7, min_distance_moving_m=0.7),  # a near miss
        _episode(collision=True, reached_goal=False, min_distance_m=0.15,
                 min_distance_moving_m=0.15, contact=True),
        _episode(min_distance_m=0.0, min_distance_moving_m=0.0, contact_while_stopped=True,
                 contact_while_driving_away=True, contact=True),  # set off too early
        _episode(min_distance_m=None, min_distance_moving_m=None),  # nobody there
    ]
    s = evaluate.summarize(episodes, near_miss_distance=1.0)
    assert s["collision_rate"] == pytest.approx(1 / 6, abs=1e-4) and s["collisions"] == 1
    assert s["contacts_while_stopped"] == 3
    assert s["contact_while_stopped_rate"] == pytest.approx(0.5)
    assert s["contacts_while_driving_away"] == 1
    assert s["near_miss_episodes"] == 2  # the creeping one and the clean near miss
    assert s["contact_rate"] == pytest.approx(4 / 6, abs=1e-4)
    assert s["mean_min_distance_m"] == pytest.approx((0.0 + 0.0 + 0.7 + 0.15 + 0.0) / 5,
                                                     abs=1e-3)
    assert s["mean_min_distance_moving_m"] == pytest.approx(
        (2.4 + 0.6 + 0.7 + 0.15 + 0.0) / 5, abs=1e-3)


class _Stop(policies.Policy):
    """Asks for speed 0 from the first step."""

    def speed(self, obs) -> float:
        return 0.0


def test_walker_into_the_stopped_machine_is_a_contact_while_stopped_not_a_collision():
    env = PaddyAvoidEnv(scenario="head_on_approach", randomize={"enabled": False},
                        time_limit=26.0)
    try:
        out = evaluate.run_episode(env, _Stop(env), seed=0)
        # the farmer walks 20 m at 0.8 m/s straight through the machine standing still
        assert out["contact_while_stopped"] and out["contact"]
        assert not out["collision"] and not out["near_miss"] and out["near_miss_events"] == 0
        assert not out["contact_while_driving_away"]
        assert out["min_distance_m"] == 0.0
        assert out["min_distance_moving_m"] > 10.0  # it stopped with the farmer far off
        env.reset(seed=0)
        stopped_contacts = 0
        while True:
            *_, terminated, truncated, info = env.step(np.array([0.0, 0.0], np.float32))
            if info["contact_while_stopped"]:
                stopped_contacts += 1
                assert info["min_distance"] <= 0.2 and not info["moving"]
                assert not info["collision"] and not info["near_miss"] and info["contact"]
            if terminated or truncated:
                break
        assert truncated and stopped_contacts > 10
    finally:
        env.close()
    s = evaluate.summarize([out], env.config["reward"]["near_miss_distance"])
    assert s["contact_while_stopped_rate"] == 1.0 and s["near_miss_rate"] == 0.0
    assert s["collision_rate"] == 0.0


def test_machine_driving_into_a_standing_farmer_collides_on_time(make_scenario):
    scenario = make_scenario({"transplanter": {"speed": 0.7, "start_pass": 6,
                                               "start_along": 10.0},
                              "actors": [_actor("farmer", 5.0, 0.0, 180)]})
    env = PaddyAvoidEnv(scenario=str(scenario.source), randomize={"enabled": False})
    try:
        _, info = env.reset(seed=3)
        assert info["min_distance"] < 3.0  # beyond the exact range: a lower bound
        gap0 = float(env.world.min_distances(query_radius=5.0)[0])  # the exact gap
        assert info["min_distance"] <= gap0
        assert 3.0 < gap0 < 3.2  # 5 m ahead of the axle, the camera 1.77 m: ~3.1 m
        start = env.world.machine.state.xy.copy()
        gaps = []
        while True:
            *_, terminated, truncated, info = env.step(np.array([0.7, 0.0], np.float32))
            # head on, the gap shrinks by exactly the distance the machine has driven
            moved = float(np.linalg.norm(env.world.machine.state.xy - start))
            if info["min_distance"] < 2.0:  # inside the exact range
                assert info["min_distance"] == pytest.approx(gap0 - moved, abs=0.01)
            gaps.append(info["min_distance"])
            if terminated or truncated:
                break
        assert info["collision"] and not info["contact_while_stopped"] and info["contact"]
        assert info["min_distance"] <= 0.2 < gaps[-2] and info["moving"]  # the first contact
        assert 0.6 * info["t"] < gap0 - 0.2 < 0.71 * info["t"]  # cruise 0.7 m/s less slip
        out = evaluate.run_episode(env, policies.make("always_go", env), seed=3)
        assert out["collision"] and not out["contact_while_stopped"] and not out["near_miss"]
        assert out["min_distance_moving_m"] <= 0.2
    finally:
        env.close()


def test_driving_off_with_a_farmer_in_the_rear_half_is_a_contact_while_driving_away(
        make_scenario):
    # the farmer stands in the planting unit, behind the machine's middle, as it drives off
    scenario = make_scenario({"transplanter": {"speed": 0.7, "start_pass": 6,
                                               "start_along": 10.0},
                              "actors": [_actor("farmer", -0.6, 0.0, 0)]})
    env = PaddyAvoidEnv(scenario=str(scenario.source), randomize={"enabled": False})
    try:
        out = evaluate.run_episode(env, policies.make("always_go", env), seed=0)
    finally:
        env.close()
    assert out["contact_while_driving_away"] and out["contact"] and out["reached_goal"]
    assert not out["collision"] and not out["contact_while_stopped"]
    assert not out["near_miss"]  # it touched the farmer: no miss
    assert out["min_distance_m"] == 0.0 and out["min_distance_moving_m"] == 0.0
