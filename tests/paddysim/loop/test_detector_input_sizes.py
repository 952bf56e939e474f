"""The shipped detector at another input size than it was trained at: the anchors stay in
input pixels, so a rendered farmer's box is the same in frame pixels at 512×384 and at
640×480 (rescaling the anchors with the input used to blow the box up 1.25× per side);
the onnxruntime runtime gives the torch runtime's boxes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from paddysim.scenario import load_scenario
from paddysim.sensors import groundtruth
from paddysim.world.world import World
from perception.boxes import iou_xyxy
from perception.build import RUNTIMES, build_detector, merge_config
from perception.detector.detector import Detector
from perception.errors import InputError

SHIPPED = Path(__file__).resolve().parents[3] / "assets" / "models" / "yolov3-paddy-lite.pt"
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
    best = float(iou_xyxy(persons[:1, :4], np.array([truth], float))[0, 0])
    assert best > 0.75, (size, persons[0, :4].tolist(), truth)


def test_onnxruntime_gives_the_same_boxes(frame_and_truth) -> None:
    """``detector.runtime: onnxruntime`` exports the weights and runs them there: the same
    boxes within 0.5 px and scores within 1e-3 as the torch runtime."""
    pytest.importorskip("onnxruntime")
    pytest.importorskip("onnx")
    rgb, _ = frame_and_truth
    out = {}
    for runtime in RUNTIMES:
        cfg = merge_config({"detector": {"runtime": runtime, "precision": "fp32",
                                         "conf_threshold": 0.1}})["detector"]
        out[runtime] = build_detector(cfg)(rgb)
    a, b = out["torch"], out["onnxruntime"]
    assert len(a) >= 1 and a.shape == b.shape
    assert np.abs(a[:, :4] - b[:, :4]).max() <= 0.5
    assert np.abs(a[:, 4] - b[:, 4]).max() <= 1e-3 and np.array_equal(a[:, 5], b[:, 5])


def test_a_bad_runtime_names_the_setting() -> None:
    with pytest.raises(InputError, match="detector.runtime: 'tensorrt'"):
        merge_config({"detector": {"runtime": "tensorrt"}})  # the schema refuses it first
    cfg = {**merge_config(None)["detector"], "runtime": "tensorrt"}
    with pytest.raises(InputError, match="detector.runtime: 'tensorrt'"):
        build_detector(cfg)  # and the builder, given a dict that skipped the schema
    cfg = merge_config({"detector": {"runtime": "onnxruntime", "precision": "bf16"}})["detector"]
    with pytest.raises(InputError, match="fp32 or int8"):
        build_detector(cfg)


@pytest.mark.parametrize("runtime", RUNTIMES)
def test_the_input_size_setting_reaches_both_runtimes(frame_and_truth, runtime) -> None:
    if runtime == "onnxruntime":
        pytest.importorskip("onnxruntime")
        pytest.importorskip("onnx")
    rgb, truth = frame_and_truth
    cfg = merge_config({"detector": {"runtime": runtime, "input_size": "640x480"}})["detector"]
    persons = (out := build_detector(cfg)(rgb))[out[:, 5] == 0]
    assert float(iou_xyxy(persons[:1, :4], np.array([truth], float))[0, 0]) > 0.75
    with pytest.raises(InputError, match="detector.input_size"):  # the schema refuses it
        merge_config({"detector": {"runtime": runtime, "input_size": "640x470"}})
    with pytest.raises(InputError, match="detector.input_size"):  # and so does the builder
        build_detector({**cfg, "input_size": "640x470"})
