"""The loss: near zero on targets built from the model's own predictions; falls on over-fit."""

from __future__ import annotations

import pytest
import torch

from perception.detector import build_model
from perception.detector.datasets import read_dataset
from perception.detector.decode import decode
from perception.detector.detector import bf16_supported
from perception.detector.loss import yolo_loss
from perception.detector.train import train
from perception.detector.train_data import DetectionDataset, collate
from perception.detector.weights import load_weights
from perception.errors import InputError


def test_loss_near_zero_on_own_predictions() -> None:
    torch.manual_seed(0)
    model = build_model("yolov3-paddy-lite", input_size=128).eval()
    with torch.no_grad():
        maps = [m.clone() for m in model(torch.rand(2, 3, 128, 128))]
    # confident everywhere it says "nothing"; boxes the exact anchor size (tw = th = 0)
    chosen = [(0, 0, 1, 1, 2, 0), (1, 1, 0, 5, 3, 1), (1, 0, 2, 3, 0, 1)]  # b, scale, a, j, i, cls
    views = [m.view(2, 3, 7, m.shape[-2], m.shape[-1]) for m in maps]
    for v in views:
        v[:, :, 4] = -20.0
        v[:, :, 2:4] = 0.0
    for b, s, a, j, i, c in chosen:
        views[s][b, a, 4, j, i] = 20.0
        views[s][b, a, 5:, j, i] = -20.0
        views[s][b, a, 5 + c, j, i] = 20.0
    anchors = model.anchors
    decoded = decode(maps, anchors, model.strides, 2)
    rows = []
    for b, s, a, j, i, c in chosen:
        h = w = maps[s].shape[-1]
        offset = sum(3 * maps[k].shape[-1] ** 2 for k in range(s))
        box = decoded[b, offset + (a * h + j) * w + i, :4]
        rows.append(torch.cat([torch.tensor([float(b), float(c)]), box]))
    total, parts = yolo_loss(maps, torch.stack(rows), anchors, model.strides, 2)
    assert float(total) < 1e-3, parts
    assert set(parts) >= {"loss", "conf", "class", "bbox", "output_0_loss", "output_1_loss"}
    # the same maps with shuffled classes must cost a lot more
    wrong = torch.stack(rows)
    wrong[:, 1] = 1 - wrong[:, 1]
    assert float(yolo_loss(maps, wrong, anchors, model.strides, 2)[0]) > 10.0


def test_loss_parts_add_up() -> None:
    model = build_model("yolov3-lite", input_size=64)
    maps = model(torch.rand(2, 3, 64, 64))
    targets = torch.tensor([[0, 0, 5.0, 5.0, 30.0, 50.0], [1, 1, 10.0, 20.0, 60.0, 40.0]])
    total, parts = yolo_loss(maps, targets, model.anchors, model.strides, 2)
    per_scale = sum(parts[f"output_{s}_loss"] for s in range(3))
    assert abs(per_scale - parts["loss"]) < 1e-3 * max(1.0, parts["loss"])
    assert abs(parts["conf"] + parts["class"] + parts["bbox"] - parts["loss"]) < 1e-3 * parts["loss"]
    total.backward()  # differentiable
    empty, _ = yolo_loss(model(torch.rand(1, 3, 64, 64)), torch.zeros(0, 6), model.anchors,
                         model.strides, 2)
    assert torch.isfinite(empty)


def overfit_parts(dataset, bf16: bool = False, steps: int = 40, loss_fn=yolo_loss) -> list[dict]:
    """Loss parts per Adam step on the same 8 images (``loss_fn``: yolo_loss or
    sim_loss), the forward under bf16 autocast if asked."""
    torch.manual_seed(0)
    spec = read_dataset(dataset)
    ds = DetectionDataset(list(spec.samples), spec.names, 128)
    images, targets = collate([ds[i] for i in range(8)])
    model = build_model("yolov3-paddy-lite", input_size=128).train()
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    losses = []
    for _ in range(steps):
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            maps = model(images)
        loss, parts = loss_fn([m.float() for m in maps], targets, model.anchors,
                              model.strides, 2)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(parts)
    return losses


def _overfit_losses(dataset, bf16: bool, steps: int = 40) -> list[float]:
    return [p["loss"] for p in overfit_parts(dataset, bf16, steps)]


def test_loss_falls_when_overfitting_8_images(tiny_dataset) -> None:
    losses = _overfit_losses(tiny_dataset, bf16=False)
    assert min(losses[-5:]) < 0.5 * losses[0], losses


@pytest.mark.skipif(not bf16_supported(), reason="this CPU has no native bfloat16")
def test_loss_falls_when_overfitting_8_images_under_bf16_autocast(tiny_dataset, tmp_path) -> None:
    """The trainer's mixed precision: bf16 forward, float32 loss, weights and Adam state."""
    losses = _overfit_losses(tiny_dataset, bf16=True)
    assert min(losses[-5:]) < 0.5 * losses[0], losses
    # and through train(): float32 weights come out, and the summary says how they were made
    summary = train(tiny_dataset, "yolov3-paddy-lite", tmp_path / "bf16", epochs=1,
                    batch_size=4, img_size=128, precision="bf16", quiet=True)
    assert summary["precision"] == "bf16" and summary["epochs_run"] == 1
    trained, _ = load_weights(summary["paths"]["weights"])
    assert next(trained.parameters()).dtype == torch.float32


def test_unknown_training_precision_is_refused_before_writing(tiny_dataset, tmp_path) -> None:
    with pytest.raises(InputError, match="--precision: 'fp8'"):
        train(tiny_dataset, "yolov3-paddy-lite", tmp_path / "x", precision="fp8", quiet=True)
    assert not (tmp_path / "x").exists()
