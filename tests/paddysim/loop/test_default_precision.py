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


def test_the_stack_identity_follows_the_files_and_the_arithmetic_a_default_means():
    """Resumable results (benchmark, pem validate) keep it in their fingerprint: the same
    settings text with another shipped encoder or precision is another stack."""
    from paddysim.loop.pipeline import stack_identity
    from perception.fileio import file_sha256

    shipped = stack_identity(merge_config(None))
    assert shipped["precision"] == "int8" and shipped["runtime"] == "onnxruntime"
    assert shipped["detector_sha256"] == file_sha256(assets.DETECTOR_WEIGHTS)
    assert shipped["encoder_sha256"] == file_sha256(assets.ENCODER_WEIGHTS)
    assert stack_identity({**merge_config(None), "pem": None}) == shipped  # extra keys ignored
    fp32 = stack_identity(merge_config({"detector": {"precision": "fp32"}}))
    assert fp32["precision"] == "fp32" and fp32["encoder_sha256"] == shipped["encoder_sha256"]
    teacher = assets.MODELS_DIR / "encoder.pt"
    if teacher.is_file():
        other = stack_identity(merge_config({"encoder": {"weights": str(teacher)}}))
        assert other["encoder_sha256"] != shipped["encoder_sha256"]


def test_a_real_track_benchmark_is_fingerprinted_by_its_stack():
    from paddysim.envs.paddy_avoid import env_perception_config
    from paddysim.hazard.benchmark import BenchmarkSetup

    def setup(obs: str, **detector) -> dict:
        perception = {**env_perception_config({"detector": detector} if detector else None),
                      "pem": None}
        return BenchmarkSetup("v1", [], [0], "stop_until_clear", obs,
                              {"perception": perception}).fingerprint()

    assert "stack" not in setup("ground_truth")  # ground truth runs no stack
    shipped, fp32 = setup("tracks"), setup("tracks", precision="fp32")
    assert shipped["stack"]["precision"] == "int8" and fp32["stack"]["precision"] == "fp32"
