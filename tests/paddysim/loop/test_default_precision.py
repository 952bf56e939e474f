"""``detector.precision: auto`` in a run's recorded settings: the precision that ran (int8
for the shipped weights under onnxruntime), never ``auto``, and fp32 wherever the int8
model cannot run."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

pytest.importorskip("onnxruntime")
pytest.importorskip("onnx")

from paddysim.loop.pipeline import merge_config, recorded_settings  # noqa: E402
from perception import assets  # noqa: E402
from perception.build import build_detector  # noqa: E402
from perception.detector.quantize import int8_path  # noqa: E402

SHIPPED_INT8 = int8_path(assets.DETECTOR_WEIGHTS)
pytestmark = pytest.mark.skipif(not SHIPPED_INT8.is_file(), reason="no shipped int8 model")


def _recorded(**detector) -> dict:
    return recorded_settings(merge_config({"detector": detector}))["detector"]


def test_the_default_records_int8_under_onnxruntime():
    settings = _recorded()
    assert settings["precision"] == "int8" and settings["runtime"] == "onnxruntime"


def test_float_is_recorded_where_int8_cannot_run(tmp_path):
    assert _recorded(precision="fp32")["precision"] == "fp32"
    assert _recorded(runtime="torch")["precision"] == "fp32"
    assert _recorded(input_size="640x480")["precision"] == "fp32"  # the int8 file's is 512x384
    mine = tmp_path / "mine.pt"
    shutil.copy(assets.DETECTOR_WEIGHTS, mine)
    assert _recorded(weights=str(mine))["precision"] == "fp32"


def test_auto_builds_the_int8_model():
    rng = np.random.default_rng(0)
    image = np.full((480, 640, 3), (96, 104, 80), np.uint8)
    image += rng.integers(0, 12, image.shape, dtype=np.uint8)
    image[200:330, 300:340] = (200, 60, 50)
    base = {**merge_config(None)["detector"], "conf_threshold": 0.05, "threads": 1}
    auto = build_detector(base)(image)
    int8 = build_detector({**base, "precision": "int8", "runtime": "onnxruntime"})(image)
    fp32 = build_detector({**base, "precision": "fp32"})(image)
    assert np.array_equal(auto, int8) and len(auto) >= 1
    assert auto.shape != fp32.shape or not np.array_equal(auto, fp32)  # not the float network
