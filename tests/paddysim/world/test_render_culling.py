"""What the renderer skips changes no pixel: frustum culling, the shadow-map pass."""

from __future__ import annotations

import pkgutil

import numpy as np
import pytest

from paddysim.sensors.camera import CameraConfig
from paddysim.world import egl_shadow
from paddysim.world.frustum import Frustum
from paddysim.world.world import World

DRIVING = {"transplanter": {"speed": 0.7, "start_pass": 6, "start_along": 10.0}}


def farmer(ahead: float, left: float, **extra) -> dict:
    return {"kind": "farmer", "start": [ahead, left], "heading": 90, "height": 1.7, **extra}


def test_frustum_keeps_spheres_that_touch_the_view_and_drops_the_rest():
    cfg = CameraConfig()  # 640x480, fx = fy ~ 532.5
    K = cfg.intrinsics()
    frustum = Frustum(K, cfg.width, cfg.height, np.eye(4), near=0.1, far=300.0)  # looks +z
    edge_x = 10.0 * (cfg.width / 2) / K[0, 0]  # the right image edge at z = 10 m
    centres = np.array([[0, 0, 10.0], [0, 0, -5.0], [edge_x + 0.2, 0, 10.0],
                        [edge_x + 0.2, 0, 10.0], [0, 0, 0.05], [0, 0, 300.3], [0, 0, 301.0], [0, 0, 0.0]])
    radii = np.array([0.1, 0.1, 0.1, 0.3, 0.01, 0.5, 0.5, 0.2])
    # ahead; behind; just outside the right edge; overlapping it; closer than near;
    # beyond far but reaching back into it; wholly beyond far; around the camera centre
    expected = [True, False, False, True, False, True, False, True]
    assert frustum.spheres_visible(centres, radii).tolist() == expected


def test_culled_frame_equals_the_frame_with_every_body_placed(make_scenario):
    scenario = make_scenario({**DRIVING, "actors": [
        farmer(8.0, 0.5), farmer(5.0, -9.0),  # the second stands far off to the right
        {"kind": "buffalo", "start": [14.0, 3.0], "heading": 60}]})
    with World(scenario) as world:
        for _ in range(12):
            world.step()
        culled = world.render()
        # the machine sits behind its camera: all but the parts around the camera itself
        # (crossbar, camera housing) are parked, and all their mirrors
        assert world.machine_body._parked.sum() >= len(world.machine_body.uids) - 4
        assert world.machine_body._mirror_parked.all()
        assert world.actors[1].body._parked.all()  # the farmer out of view, too
        assert not world.actors[0].body._parked.any()
        world.sync()  # no frustum: every body at its true pose
        assert not world.machine_body._parked.any()
        full = world.camera.render(culled.index, culled.t, culled.world_from_camera)
        np.testing.assert_array_equal(culled.seg, full.seg)
        np.testing.assert_array_equal(culled.rgb, full.rgb)


def test_collision_queries_see_parked_parts_in_place(make_scenario):
    scenario = make_scenario({**DRIVING, "actors": [farmer(-0.5, 0.0)]})  # under the machine
    with World(scenario) as world:
        world.step()
        world.render()  # parks the machine (behind the camera) and this farmer
        assert world.actors[0].body._parked.all()
        assert world.min_distances()[0] == pytest.approx(0.0, abs=1e-6)


def test_shadow_pass_is_off_and_showed_nothing(make_scenario, monkeypatch):
    from paddysim.world import bullet

    loader = pkgutil.get_loader("eglRenderer")
    # the pass switched on needs a fresh session, and the session it drew on is not kept
    monkeypatch.setenv(bullet.REUSE_ENV, "0")
    bullet.release_idle()
    with World(make_scenario({**DRIVING, "actors": [farmer(6.0, 0.3)]})) as world:
        if not world.session.egl:
            pytest.skip("the EGL plugin does not load here")
        assert world.session.shadow_pass is False
        world.step()
        without = world.render()
        pose = without.world_from_camera
        try:
            assert egl_shadow.set_shadow_pass(loader.get_filename(), True)
            with_pass = world.camera.render(without.index, without.t, pose)
        finally:
            egl_shadow.disable_shadow_pass(loader.get_filename())
        np.testing.assert_array_equal(without.seg, with_pass.seg)
        diff = np.abs(without.rgb.astype(int) - with_pass.rgb.astype(int))
        assert diff.mean() < 3.0


def test_shadow_switch_writes_nothing_into_a_file_without_the_flag(tmp_path):
    not_elf = tmp_path / "plugin.so"
    not_elf.write_bytes(b"not an ELF file at all")
    assert egl_shadow.set_shadow_pass(str(not_elf), False) is False


def _every_pair(world, within: float) -> list[float]:
    """The closest-point distance over every machine-part x actor-part pair (the query
    min_distances prunes), with every body placed."""
    import math

    import pybullet as p

    world.sync()
    out = []
    for actor in world.actors:
        best = math.inf
        for mu in world.machine_body.uids:
            for au in actor.body.uids:
                for pt in p.getClosestPoints(mu, au, within,
                                             physicsClientId=world.session.client):
                    best = min(best, pt[8])
        out.append(best)
    return out


def test_pruned_closest_points_equal_the_every_pair_query(make_scenario):
    # a farmer walking past the machine's side and a buffalo standing ahead of its front:
    # both come within the query radius, at changing part-to-part distances
    scenario = make_scenario({**DRIVING, "actors": [
        {**farmer(3.0, 1.6), "script": [{"walk_to": [-2.0, 1.4], "speed": 0.8}]},
        {"kind": "buffalo", "start": [4.5, -0.3], "heading": 90}]})
    compared = 0
    with World(scenario) as world:
        for _ in range(120):
            world.step()
            got = world.min_distances(query_radius=3.0)
            want = _every_pair(world, 4.0)
            for g, w in zip(got, want, strict=True):
                if w < 3.0:  # within the exact range (beyond it: the centre estimate)
                    assert g == pytest.approx(max(w, 0.0), abs=1e-9)
                    compared += 1
    assert compared > 100


def test_capture_without_the_mask_pass_draws_the_same_colour_and_depth(make_scenario):
    with World(make_scenario({**DRIVING, "actors": [farmer(6.0, 0.3)]})) as world:
        world.step()
        pose = world.render().world_from_camera
        rgba, depth, seg = world.camera.capture(pose)
        rgba_only, depth_only, no_seg = world.camera.capture(pose, segmentation=False)
        np.testing.assert_array_equal(rgba, rgba_only)
        np.testing.assert_array_equal(depth, depth_only)
        assert (no_seg == -1).all()
        assert (seg == world.actors[0].body.uids[1]).any()  # the torso is in the mask


def test_render_layers_benchmark_puts_every_layer_back(make_scenario):
    from paddysim.bench.sim import LAYERS, _layer_switches

    scenario = make_scenario({**DRIVING, "actors": [
        farmer(6.0, 0.3), {"kind": "buffalo", "start": [12.0, -2.0], "heading": 60}]})
    with World(scenario) as world:
        world.step()
        pose = world.render().world_from_camera
        before = world.camera.capture(pose)
        tiles_before = world.field._uid[world.field._uid >= 0].copy()
        switches = _layer_switches(world)
        for layer in LAYERS:
            switches[layer][0]()
        empty_rgba, empty_depth, empty_seg = world.camera.capture(pose)
        assert (empty_seg == -1).all() and (empty_depth == 1.0).all()  # nothing drawn
        for layer in reversed(LAYERS):
            switches[layer][1]()
        after = world.camera.capture(pose)
        np.testing.assert_array_equal(before[0], after[0])
        np.testing.assert_array_equal(before[1], after[1])
        # seedling tiles come back as new bodies (new uids), everything else as it was
        tiles_after = world.field._uid[world.field._uid >= 0]
        assert len(tiles_after) == len(tiles_before) > 0
        np.testing.assert_array_equal(np.where(np.isin(before[2], tiles_before), -2, before[2]),
                                      np.where(np.isin(after[2], tiles_after), -2, after[2]))
