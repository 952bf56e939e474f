"""Shapes, block counts and FLOPs of every named config."""

from __future__ import annotations

import functools

import pytest
import torch

from perception.detector import CONFIGS, build_model
from perception.detector.flops import gflops


@functools.cache
def _model(name: str):
    return build_model(name).eval()


@pytest.mark.parametrize("name", sorted(CONFIGS))
@pytest.mark.parametrize("size", [320, 416])
def test_output_shapes(name: str, size: int) -> None:
    model = _model(name)
    with torch.no_grad():
        maps = model(torch.zeros(1, 3, size, size))
    expected = [size // 32, size // 16] + ([size // 8] if model.config.head == "standard" else [])
    assert [m.shape[-1] for m in maps] == expected
    assert all(m.shape[:2] == (1, 3 * (5 + 2)) for m in maps)
    assert model.grids(size) == expected
    pred = model.predict(torch.zeros(2, 3, size, size))
    assert pred.shape == (2, sum(3 * g * g for g in expected), 7)


def test_paper_grids_at_416() -> None:
    assert build_model("yolov3-paddy-lite").grids(416) == [13, 26]
    assert build_model("yolov3-lite").grids(416) == [13, 26, 52]


def test_full_backbone_has_23_residual_blocks() -> None:
    assert build_model("yolov3-paddy").residual_blocks() == 23
    assert build_model("yolov3").residual_blocks() == 23
    assert build_model("yolov3-paddy-lite").residual_blocks() < 23


def test_anchor_counts() -> None:
    assert tuple(build_model("yolov3-paddy").anchors.shape) == (2, 3, 2)
    assert tuple(build_model("yolov3").anchors.shape) == (3, 3, 2)


def test_improved_is_cheaper_than_standard() -> None:
    for improved, standard in (("yolov3-paddy-lite", "yolov3-lite"),):
        assert gflops(build_model(improved), 416) < gflops(build_model(standard), 416)


def test_fused_model_matches_unfused() -> None:
    model = build_model("yolov3-paddy-lite")
    model.train()
    with torch.no_grad():  # give BN non-trivial running statistics
        model(torch.rand(4, 3, 128, 128))
    model.eval()
    x = torch.rand(1, 3, 128, 128)
    with torch.no_grad():
        ref = model.predict(x)
        import copy
        fused = copy.deepcopy(model).fuse().predict(x)
    assert torch.allclose(ref, fused, atol=1e-3, rtol=1e-4)


def test_input_not_multiple_of_32_rejected() -> None:
    with pytest.raises(ValueError):
        build_model("yolov3-paddy-lite", input_size=300)
