"""``detector.device``: cpu (the default, unchanged) or cuda, refused where torch sees no GPU."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from perception.build import build_detector, merge_config
from perception.detector import Detector, build_model
from perception.errors import InputError


def test_the_default_is_the_cpu_and_gives_the_same_boxes() -> None:
    torch.manual_seed(0)
    model = build_model("yolov3-paddy-lite", input_size=64)
    image = np.random.default_rng(1).integers(0, 255, (48, 64, 3), dtype=np.uint8)
    default = Detector(model, conf_threshold=0.0)
    on_cpu = Detector(model, conf_threshold=0.0, device="cpu")
    assert default.device == "cpu"
    assert np.array_equal(default.detect(image), on_cpu.detect(image))
    assert merge_config(None)["detector"]["device"] == "cpu"


def test_the_setting_is_checked() -> None:
    with pytest.raises(InputError, match="detector.device"):
        merge_config({"detector": {"device": "tpu"}})
    cfg = merge_config({"detector": {"device": "cuda", "runtime": "onnxruntime"}})["detector"]
    with pytest.raises(InputError, match="runs on the CPU only"):
        build_detector(cfg)


@pytest.mark.skipif(torch.cuda.is_available(), reason="this host has a GPU")
def test_cuda_without_a_gpu_is_refused_naming_the_setting() -> None:
    cfg = merge_config({"detector": {"device": "cuda"}})["detector"]
    with pytest.raises(InputError, match=r"detector.device: 'cuda' needs a GPU that torch sees"):
        build_detector(cfg)
    with pytest.raises(InputError, match="'cuda' needs a GPU"):
        Detector(build_model("yolov3-paddy-lite", input_size=64), device="cuda")
