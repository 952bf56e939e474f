"""Multi-scale training: batch and boxes resized together to multiples of 32 px, seeded
draws, the recipe switch, and a training run that uses it."""

from __future__ import annotations

import json

import pytest
import torch

from perception.cli import main
from perception.detector import build_model
from perception.detector.loss_sim import sim_loss
from perception.detector.multiscale import MultiScale, rescale_batch, scaled_size
from perception.detector.recipe import make_recipe
from perception.errors import InputError


def test_sizes_round_to_the_stride() -> None:
    assert scaled_size(384, 512, 0.75) == (288, 384)
    assert scaled_size(384, 512, 1.25) == (480, 640)
    assert scaled_size(320, 416, 1.1) == (352, 448)  # 352, 457.6 → 448
    assert scaled_size(64, 64, 0.1) == (32, 32)


def test_a_batch_and_its_boxes_scale_together() -> None:
    images = torch.zeros(2, 3, 384, 512)
    images[1, :, 96:192, 128:256] = 1.0  # a bright block: x 128–256, y 96–192
    targets = torch.tensor([[1, 0, 128.0, 96.0, 256.0, 192.0]])
    out, boxes = rescale_batch(images, targets, 1.25)
    assert out.shape == (2, 3, 480, 640)
    assert boxes[0, 2:].tolist() == [160.0, 120.0, 320.0, 240.0]
    assert targets[0, 2].item() == 128.0  # the input is not changed in place
    inside = out[1, 0, 121:239, 161:319]
    assert inside.min() > 0.99 and out[1, 0, :118].max() < 0.01  # the block moved with them
    same, same_boxes = rescale_batch(images, targets, 1.0)
    assert same is images and same_boxes is targets


def test_draws_are_seeded_and_the_loss_runs_at_each_size() -> None:
    images, targets = torch.rand(2, 3, 96, 128), torch.tensor([[0, 0, 20.0, 10.0, 60.0, 80.0]])
    a, b = MultiScale((0.75, 1.0, 1.25), 5), MultiScale((0.75, 1.0, 1.25), 5)
    shapes_a = [a(images, targets)[0].shape[-2:] for _ in range(12)]
    shapes_b = [b(images, targets)[0].shape[-2:] for _ in range(12)]
    assert shapes_a == shapes_b and len(set(shapes_a)) > 1
    model = build_model("yolov3-paddy-lite", input_size=128)
    for scale in (0.75, 1.25):
        batch, boxes = rescale_batch(images, targets, scale)
        loss, parts = sim_loss(model(batch), boxes, model.anchors, model.strides, 2, 2.0)
        assert torch.isfinite(loss) and parts["bbox"] > 0


def test_the_recipe_switch() -> None:
    assert make_recipe("sim").multi_scale == ()
    assert make_recipe("sim", multi_scale=True).multi_scale == (0.75, 1.0, 1.25)
    assert make_recipe("sim", multi_scale=(0.5, 1.0)).multi_scale == (0.5, 1.0)
    with pytest.raises(InputError, match="--multi-scale"):
        make_recipe("sim", multi_scale=(0.0, 1.0))
    with pytest.raises(InputError, match="--recipe paper: --multi-scale"):
        make_recipe("paper", multi_scale=True)


def test_training_with_it(tiny_dataset, tmp_path, capsys) -> None:
    rc = main(["train", "--data", str(tiny_dataset), "--out", str(tmp_path / "ms"),
               "--recipe", "sim", "--multi-scale", "--epochs", "1", "--batch-size", "4",
               "--img-size", "64", "--val-images", "2", "--quiet"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["recipe"]["multi_scale"] == [0.75, 1.0, 1.25]
    rc = main(["train", "--data", str(tiny_dataset), "--out", str(tmp_path / "bad"),
               "--recipe", "sim", "--multi-scale", "1,x", "--epochs", "1", "--quiet"])
    assert rc == 2 and "--multi-scale '1,x'" in capsys.readouterr().err
