"""docs/plugins.md states the ONNX detector's input as the code has it: ``(B, 3, H, W)``,
and the shipped detector file's own size (what ``perception export onnx`` writes)."""

from __future__ import annotations

from pathlib import Path

import pytest

from perception import assets
from perception.detector.onnx_detector import LAYOUT
from perception.detector.weights import load_weights

DOC = Path(__file__).resolve().parents[2] / "docs" / "plugins.md"


def test_the_onnx_input_layout_is_the_readers():
    text = DOC.read_text(encoding="utf-8")
    assert "input (B, 3, H, W) float32 RGB in [0, 1], letterboxed" in LAYOUT
    assert "one tensor `(B, 3, H, W)` float32, RGB in [0, 1]" in text
    assert "(B, 3, S, S)" not in text


@pytest.mark.skipif(not assets.DETECTOR_WEIGHTS.is_file(), reason="no shipped weights")
def test_the_shipped_detectors_input_size_is_the_one_documented():
    model, _ = load_weights(assets.DETECTOR_WEIGHTS)
    width, height = model.input_wh
    text = DOC.read_text(encoding="utf-8")
    assert f"is trained at {width}×{height} (W×H" in text
    assert f"`images` `(batch, 3, {height}, {width})`" in text
    assert f"`input_size` `{width}x{height}`" in text
