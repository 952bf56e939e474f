"""The issue-16 figure: on crossing_farmer, the ONNX plug-in's det.txt is within 0.5 px and
1e-3 score of the built-in detector's (the exported shipped weights)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("onnxruntime")
pytest.importorskip("onnx")

from paddysim.loop import (
    pipeline,  # noqa: E402
    runner,
)
from paddysim.scenario import load_scenario  # noqa: E402
from perception import assets  # noqa: E402
from perception.detector.export import export_onnx  # noqa: E402
from perception.mot_io import read_detections  # noqa: E402


@pytest.mark.slow
def test_onnx_detections_match_the_builtin_detector_on_crossing_farmer(tmp_path):
    if not assets.DETECTOR_WEIGHTS.is_file():
        pytest.skip("no shipped detector weights")
    model = export_onnx(assets.DETECTOR_WEIGHTS, tmp_path / "lite.onnx")
    scenario = load_scenario("crossing_farmer")
    options = runner.RunOptions(frames=40, video=False, progress=False, plots=False)
    dets = {}
    for name, kind in (("builtin", "yolo"), ("onnx", f"onnx:{model}")):
        config = pipeline.default_config()
        config["detector"].update(kind=kind, threads=1, precision="fp32")
        config["tracker"]["kind"] = "none"
        runner.run(scenario, tmp_path / name, options, pipeline.build(config, scenario.seed))
        dets[name] = read_detections(tmp_path / name / "det.txt")
    a, b = dets["builtin"], dets["onnx"]
    assert len(a) >= 35 and a.shape == b.shape and np.array_equal(a[:, 0], b[:, 0])
    assert np.abs(xyxy(a) - xyxy(b)).max() <= 0.5
    assert np.abs(a[:, 6] - b[:, 6]).max() <= 1e-3 and np.array_equal(a[:, 7], b[:, 7])


def xyxy(rows: np.ndarray) -> np.ndarray:
    return np.concatenate([rows[:, 2:4], rows[:, 2:4] + rows[:, 4:6]], axis=1)
