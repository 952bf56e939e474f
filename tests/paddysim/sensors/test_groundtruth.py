"""Ground truth: boxes where the camera model says, occlusion, reflections."""

from __future__ import annotations

import numpy as np
import pytest

from paddysim.sensors import groundtruth
from paddysim.sensors.camera import project
from paddysim.world.bullet import p
from paddysim.world.world import World

STILL = {"transplanter": {"speed": 0.0, "start_pass": 8, "start_along": 8.0}}


def farmer(ahead: float, left: float, **extra) -> dict:
    return {"kind": "farmer", "start": [ahead, left], "heading": 90, "height": 1.7,
            "hat": False, **extra}


def _add_box(world: World, centre, half, rgba=(0.8, 0.1, 0.1, 1.0)) -> int:
    cid = world.session.client
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=list(half), rgbaColor=list(rgba),
                              physicsClientId=cid)
    return p.createMultiBody(0, -1, vis, list(centre), physicsClientId=cid)


def test_a_box_renders_where_the_camera_model_projects_it(make_scenario):
    with World(make_scenario({**STILL, "field": {"reflections": False}})) as world:
        pose = world.camera_pose()
        forward = pose[:3, 2] * np.array([1, 1, 0])
        centre = pose[:3, 3] * np.array([1, 1, 0]) + 8.0 * forward / np.linalg.norm(forward)
        centre[2] = 0.8
        half = np.array([0.3, 0.3, 0.5])
        uid = _add_box(world, centre, half)
        frame = world.render()
        rows, cols = np.nonzero(frame.seg == uid)
        corners = centre + np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1)
                                     for sz in (-1, 1)]) * half
        uv, z = project(frame.K, frame.world_from_camera, corners)
        assert (z > 0).all()
        expected = [uv[:, 0].min(), uv[:, 1].min(), uv[:, 0].max(), uv[:, 1].max()]
        seen = [cols.min(), rows.min(), cols.max() + 1, rows.max() + 1]
        np.testing.assert_allclose(seen, expected, atol=1.0)


def test_unoccluded_farmer_visible_box_matches_amodal(make_scenario):
    with World(make_scenario({**STILL, "actors": [farmer(8.0, 0.5)]})) as world:
        world.step()
        frame = world.render()
        (gt,) = groundtruth.compute(frame, world.actors, world.uid_to_actor)
        assert gt.class_name == "person" and gt.actor_id == 1
        np.testing.assert_allclose(gt.visible_box, gt.amodal_box, atol=2.5)
        assert gt.visibility > 0.85 and gt.truncation == 0.0
        assert 6.0 < gt.distance < 7.0  # the camera is 1.72 m ahead of the rear axle
        # a 1.7 m farmer ~6.5 m from the camera: height in pixels ~ fy * 1.5 m / 6.5 m
        height_px = gt.visible_box[3] - gt.visible_box[1]
        assert 100 < height_px < 140


def test_half_occluded_farmer_has_half_box_and_visibility(make_scenario):
    with World(make_scenario({**STILL, "actors": [farmer(9.0, 0.0)]})) as world:
        world.step()
        frame = world.render()
        (full,) = groundtruth.compute(frame, world.actors, world.uid_to_actor)
        x1, _, x2, _ = full.amodal_box
        mid_u = (x1 + x2) / 2
        # a tall wall 4 m from the camera whose right edge projects at the farmer's centre
        pose = frame.world_from_camera
        z_wall = 4.0
        k = frame.K
        right_edge_x = (mid_u - k[0, 2]) / k[0, 0] * z_wall  # camera x at depth z_wall
        cam_pt = np.array([right_edge_x - 1.0, 0.0, z_wall])
        centre = pose[:3, :3] @ cam_pt + pose[:3, 3]
        forward = pose[:3, 2] * np.array([1, 1, 0])
        yaw = np.arctan2(forward[1], forward[0])
        cid = world.session.client
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.02, 1.0, 2.0],
                                  rgbaColor=[0.2, 0.2, 0.9, 1], physicsClientId=cid)
        p.createMultiBody(0, -1, vis, [centre[0], centre[1], 1.0],
                          p.getQuaternionFromEuler([0, 0, yaw]), physicsClientId=cid)
        frame = world.render()
        (half,) = groundtruth.compute(frame, world.actors, world.uid_to_actor)
        vis_w = half.visible_box[2] - half.visible_box[0]
        amodal_w = half.amodal_box[2] - half.amodal_box[0]
        assert 0.35 < vis_w / amodal_w < 0.65
        assert 0.3 < half.visibility < 0.7
        assert half.visible_box[0] >= mid_u - 2.0  # only the right half is seen


def test_reflections_never_enter_the_visible_box(make_scenario):
    boxes = {}
    for reflect in (True, False):
        scenario = make_scenario({**STILL, "field": {"reflections": reflect},
                                  "actors": [farmer(7.0, 0.0)]}, name=f"r{reflect}")
        with World(scenario) as world:
            world.step()
            frame = world.render()
            (gt,) = groundtruth.compute(frame, world.actors, world.uid_to_actor)
            boxes[reflect] = gt
            if reflect:  # the mirrored copy is rendered (a reflection) but is never the actor
                mirror_uids = world.actors[0].body.mirror_uids
                assert not np.isin(world.uid_to_actor[mirror_uids], [0]).any()
    assert len(boxes[True].visible_box) == 4
    np.testing.assert_allclose(boxes[True].visible_box, boxes[False].visible_box, atol=1.0)
    # the reflection hangs below the waterline: the box must stop at the feet's waterline
    assert boxes[True].visible_box[3] <= boxes[True].amodal_box[3] + 1.5


@pytest.mark.parametrize("ahead", [60.0])
def test_actor_outside_the_image_has_no_ground_truth(make_scenario, ahead):
    with World(make_scenario({**STILL, "actors": [farmer(8.0, 40.0)]})) as world:
        world.step()
        frame = world.render()
        assert groundtruth.compute(frame, world.actors, world.uid_to_actor) == []
