"""The shipped detector at another input size than it was trained at: the anchors stay in
input pixels, so a rendered farmer's box is the same in frame pixels at 512×384 and at
640×480 (rescaling the anchors with the input used to blow the box up 1.25× per side)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from paddysim import groundtruth
from paddysim.scenario import load_scenario
from paddysim.world.world import World
from perception.detector.detector import Detector
from perception.detector.nms import box_iou

SHIPPED = Path(__file__).resolve().parents[2] / "assets" / "models" / "yolov3-paddy-lite.pt"
STILL = {"transplanter": {"speed": 0.0, "start_pass": 8, "start_along": 8.0},
         "actors": [{"kind": "farmer", "start": [12.0, 0.5], "heading": 90, "height": 1.7,
                     "hat": False}]}


@pytest.fixture(scope="module")
def frame_and_truth(tmp_path_factory):
    path = tmp_path_factory.mktemp("sizes") / "farmer.yaml"
    path.write_text(yaml.safe_dump(STILL))
    with World(load_scenario(str(path))) as world:
        world.step()
        frame = world.render()
        (gt,) = groundtruth.compute(frame, world.actors, world.uid_to_actor)
    return frame.rgb, gt.box


@pytest.mark.parametrize("size", [(512, 384), (640, 480), (416, 416)])
def test_the_box_holds_at_every_input_size(frame_and_truth, size) -> None:
    rgb, truth = frame_and_truth
    det = Detector.from_weights(SHIPPED, threads=1, conf_threshold=0.3, input_size=size[0],
                                input_height=size[1], box_merge=0.6)
    (out,) = det([rgb])
    persons = out[out[:, 5] == 0]
    assert len(persons) >= 1
    best = float(box_iou(persons[:1, :4], np.array([truth], float))[0, 0])
    assert best > 0.75, (size, persons[0, :4].tolist(), truth)
