"""The sim recipe: positives, IoU losses, the centre decode, EMA, schedule, and training."""

from __future__ import annotations

import json
import math

import pytest
import torch
from test_loss import overfit_parts

from perception.cli import main
from perception.detector import build_model
from perception.detector.assign import assign
from perception.detector.box_iou import paired_iou
from perception.detector.decode import cell_offsets, decode
from perception.detector.ema import ModelEMA
from perception.detector.loss_sim import SimLossConfig, sim_loss
from perception.detector.recipe import make_recipe
from perception.detector.schedule import cosine_lr
from perception.detector.train import train
from perception.detector.weights import load_weights
from perception.errors import InputError

# two scales at a 128 px input: 4×4 (stride 32) and 8×8 (stride 16)
ANCHORS = torch.tensor([[[40.0, 40.0], [60.0, 30.0], [100.0, 100.0]],
                        [[10.0, 10.0], [12.0, 24.0], [20.0, 20.0]]])
STRIDES = (32, 16)
GRIDS = [(4, 4), (8, 8)]


def test_single_assignment_is_the_papers_one_anchor_one_cell() -> None:
    # a 12×24 box centred at (50, 70): best shape IoU is anchor 1 of the fine scale
    t = torch.tensor([[0, 1, 44.0, 58.0, 56.0, 82.0]])
    pos = assign(t, ANCHORS, STRIDES, GRIDS, mode="single")
    assert len(pos[0].batch) == 0 and len(pos[1].batch) == 1
    assert (int(pos[1].anchor[0]), int(pos[1].gj[0]), int(pos[1].gi[0])) == (1, 4, 3)
    assert torch.allclose(pos[1].offset[0], torch.tensor([50 / 16 - 3, 70 / 16 - 4]))


def test_multi_assignment_takes_every_fitting_anchor_at_three_cells() -> None:
    t = torch.tensor([[0, 1, 44.0, 58.0, 56.0, 82.0]])  # 12×24 at (50, 70)
    pos = assign(t, ANCHORS, STRIDES, GRIDS, mode="multi")
    # fine scale: all three anchors are within 4× on both sides; coarse: 40×40 (3.3×) and
    # 60×30 (5× in w: out), 100×100 (out)
    fine = {(int(a), int(j), int(i)) for a, j, i in zip(pos[1].anchor, pos[1].gj, pos[1].gi,
                                                         strict=True)}
    # centre cell (3, 4) in (i, j); x frac 0.125 < 0.5 → left neighbour i = 2; y frac 0.375
    # < 0.5 → the cell above, j = 3
    assert fine == {(a, j, i) for a in range(3) for j, i in ((4, 3), (4, 2), (3, 3))}
    coarse = {(int(a), int(j), int(i)) for a, j, i in zip(pos[0].anchor, pos[0].gj, pos[0].gi,
                                                           strict=True)}
    assert {a for a, _, _ in coarse} == {0}
    # offsets at neighbours reach beyond the cell, within the (−0.5, 1.5) the decode allows
    off = torch.cat([pos[0].offset, pos[1].offset])
    assert float(off.min()) > -0.5 and float(off.max()) < 1.5
    assert float(pos[1].offset[pos[1].gi == 2][0, 0]) == pytest.approx(50 / 16 - 2)


def test_an_odd_shaped_box_still_gets_its_best_anchor() -> None:
    t = torch.tensor([[0, 0, 0.0, 0.0, 120.0, 4.0]])  # 120×4: no anchor within 4×
    pos = assign(t, ANCHORS, STRIDES, GRIDS, mode="multi", neighbours=False)
    assert sum(len(p.batch) for p in pos) == 1


def test_iou_family_on_hand_computed_boxes() -> None:
    a = torch.tensor([[1.0, 1.0, 2.0, 2.0]])      # cx, cy, w, h: [0, 2] × [0, 2]
    b = torch.tensor([[2.0, 1.0, 2.0, 2.0]])      # [1, 3] × [0, 2]: overlap 2, union 6
    assert float(paired_iou(a, a, "ciou")) == pytest.approx(1.0, abs=1e-6)
    assert float(paired_iou(a, b, "iou")) == pytest.approx(1 / 3, abs=1e-6)
    assert float(paired_iou(a, b, "giou")) == pytest.approx(1 / 3, abs=1e-6)  # hull = union
    # CIoU: same aspect, centres 1 apart, hull diagonal² = 3² + 2² = 13
    assert float(paired_iou(a, b, "ciou")) == pytest.approx(1 / 3 - 1 / 13, abs=1e-6)
    far = torch.tensor([[6.0, 1.0, 2.0, 2.0]])    # [5, 7]: hull 7 × 2 = 14, union 8
    assert float(paired_iou(a, far, "giou")) == pytest.approx(-(14 - 8) / 14, abs=1e-6)


def test_centre_decode_scale_two_reaches_half_a_cell_beyond() -> None:
    t = torch.tensor([-30.0, 0.0, 30.0])
    assert torch.allclose(cell_offsets(t, 1.0), torch.sigmoid(t))
    assert torch.allclose(cell_offsets(t, 2.0), torch.tensor([-0.5, 0.5, 1.5]), atol=1e-6)


def _own_prediction_targets(model, maps, xy_scale: float, chosen):
    anchors = model.anchors
    decoded = decode(maps, anchors, model.strides, 2, xy_scale)
    rows = []
    for b, s, a, j, i, c in chosen:
        w = maps[s].shape[-1]
        offset = sum(3 * maps[k].shape[-1] ** 2 for k in range(s))
        rows.append(torch.cat([torch.tensor([float(b), float(c)]),
                               decoded[b, offset + (a * w + j) * w + i, :4]]))
    return torch.stack(rows), anchors


def test_sim_loss_box_term_vanishes_on_own_boxes_and_parts_add_up() -> None:
    torch.manual_seed(0)
    model = build_model("yolov3-paddy-lite", input_size=128).eval()
    with torch.no_grad():
        maps = [m.clone() for m in model(torch.rand(2, 3, 128, 128))]
    views = [m.view(2, 3, 7, m.shape[-2], m.shape[-1]) for m in maps]
    for v in views:
        v[:, :, 2:4] = 0.0  # boxes the exact anchor size
    chosen = [(0, 0, 1, 1, 2, 0), (1, 1, 0, 5, 3, 1)]
    targets, anchors = _own_prediction_targets(model, maps, 2.0, chosen)
    cfg = SimLossConfig(assign="single")
    total, parts = sim_loss(maps, targets, anchors, model.strides, 2, 2.0, cfg)
    assert parts["bbox"] < 1e-4 and parts["mean_iou"] == pytest.approx(1.0, abs=1e-4)
    assert parts["conf"] + parts["class"] + parts["bbox"] == pytest.approx(parts["loss"], rel=1e-4)
    assert sum(parts[f"output_{s}_loss"] for s in range(2)) == pytest.approx(parts["loss"],
                                                                               rel=1e-4)
    assert torch.isfinite(total)


def test_sim_loss_falls_when_overfitting_8_images(tiny_dataset) -> None:
    parts = overfit_parts(tiny_dataset, steps=60, loss_fn=sim_loss)
    losses, ious = [p["loss"] for p in parts], [p["mean_iou"] for p in parts]
    assert min(losses[-5:]) < 0.5 * losses[0]
    assert min(ious[-5:]) > ious[0] + 0.2 and max(ious[-5:]) > 0.6, ious


def test_ema_follows_the_live_weights_with_a_ramped_decay() -> None:
    model = torch.nn.Linear(2, 1)
    with torch.no_grad():
        model.weight.fill_(0.0)
    ema = ModelEMA(model, decay=0.9, ramp=1.0)
    with torch.no_grad():
        model.weight.fill_(1.0)
    ema.update(model)  # d = 0.9 (1 − e^−1)
    d = 0.9 * (1 - math.exp(-1))
    assert float(ema.module.weight[0, 0]) == pytest.approx(1 - d)
    for _ in range(200):
        ema.update(model)
    assert float(ema.module.weight[0, 0]) == pytest.approx(1.0, abs=1e-6)
    assert not ema.module.weight.requires_grad


def test_cosine_schedule_warms_up_then_decays_to_five_percent() -> None:
    assert cosine_lr(0, 1000, 1e-3, 100) == pytest.approx(1e-4)
    assert cosine_lr(100, 1000, 1e-3, 100) == pytest.approx(1e-3)
    assert cosine_lr(550, 1000, 1e-3, 100) == pytest.approx(1e-3 * (0.05 + 0.95 * 0.5))
    assert cosine_lr(1000, 1000, 1e-3, 100) == pytest.approx(5e-5)


def test_positive_objectness_weight_on_zero_logits() -> None:
    """All objectness logits 0: every BCE term is ln 2 whatever its target, so with weight
    w at the P positive cells of a scale's N predictions its mean is ln 2 · (N + (w−1)·P) / N."""
    model = build_model("yolov3-paddy-lite", input_size=128).eval()
    with torch.no_grad():
        maps = [m.clone() for m in model(torch.rand(2, 3, 128, 128))]
    for m in maps:
        m.view(2, 3, 7, m.shape[-2], m.shape[-1])[:, :, 4] = 0.0
    targets = torch.tensor([[0, 0, 30.0, 20.0, 60.0, 90.0], [1, 1, 10.0, 40.0, 110.0, 100.0]])
    positives = assign(targets, model.anchors, model.strides, GRIDS, "multi", 4.0, True)
    expected = {1.0: 0.0, 4.0: 0.0}
    for w in expected:
        for s, pos in enumerate(positives):
            n = 2 * 3 * GRIDS[s][0] * GRIDS[s][1]
            cells = len({(int(b), int(a), int(j), int(i)) for b, a, j, i
                         in zip(pos.batch, pos.anchor, pos.gj, pos.gi, strict=True)})
            assert cells > 0
            expected[w] += math.log(2) * (n + (w - 1) * cells) / n * (0.4, 1.0)[s] * 1.5
    for w, value in expected.items():
        cfg = SimLossConfig(obj_pos_weight=w)
        _, parts = sim_loss(maps, targets, model.anchors, model.strides, 2, 2.0, cfg)
        assert parts["conf"] == pytest.approx(value, rel=1e-5)
    assert make_recipe("sim", obj_pos_weight=4).sim_loss.obj_pos_weight == 4.0
    with pytest.raises(InputError, match="--obj-pos-weight"):
        make_recipe("sim", obj_pos_weight=0)


def test_box_weight_scales_the_box_term_only() -> None:
    """--box-weight W: the reported box term is W / 0.05 times the default's, the other
    terms unchanged; 0 or less is refused naming the flag."""
    model = build_model("yolov3-paddy-lite", input_size=128).eval()
    with torch.no_grad():
        maps = [m.clone() for m in model(torch.rand(2, 3, 128, 128))]
    targets = torch.tensor([[0, 0, 30.0, 20.0, 60.0, 90.0], [1, 1, 10.0, 40.0, 110.0, 100.0]])
    _, base = sim_loss(maps, targets, model.anchors, model.strides, 2, 2.0, SimLossConfig())
    heavy = make_recipe("sim", box_weight=0.2).sim_loss
    assert heavy.box_weight == 0.2
    _, parts = sim_loss(maps, targets, model.anchors, model.strides, 2, 2.0, heavy)
    assert base["bbox"] > 0 and parts["bbox"] == pytest.approx(4 * base["bbox"], rel=1e-6)
    assert parts["conf"] == pytest.approx(base["conf"]) and parts["class"] == base["class"]
    with pytest.raises(InputError, match="--box-weight"):
        make_recipe("sim", box_weight=0)
    with pytest.raises(InputError, match="--recipe paper: --box-weight"):
        make_recipe("paper", box_weight=0.2)


def test_paper_recipe_refuses_sim_switches() -> None:
    with pytest.raises(InputError, match="--recipe paper: --assign"):
        make_recipe("paper", assign="single")
    assert make_recipe("paper").xy_scale == 1.0 and make_recipe("sim").xy_scale == 2.0
    r = make_recipe("sim", ema=False, mosaic=False, box_loss="giou")
    assert (r.ema, r.augment.mosaic, r.sim_loss.box, r.augment.vflip) == (False, 0.0, "giou", 0.0)


def test_sim_training_ships_averaged_weights_that_decode_with_scale_two(tiny_dataset,
                                                                        tmp_path) -> None:
    out = tmp_path / "sim"
    summary = train(tiny_dataset, "yolov3-paddy-lite", out, epochs=2, batch_size=4,
                    img_size=64, recipe="sim", val_images=3, quiet=True)
    assert summary["recipe"]["name"] == "sim" and summary["recipe"]["ema"]
    assert set(summary["best_val_metrics"]) == {"AP50", "mIoU", "mIoU_matched", "fitness"}
    model, info = load_weights(out / "best.pt")
    assert model.config.xy_scale == 2.0 and info["meta"]["recipe"] == "sim"
    rows = (out / "history.csv").read_text().splitlines()
    assert len(rows) == 3
    # resuming the folder with the paper's recipe is refused, naming the field
    with pytest.raises(InputError, match="--recipe sim, not paper"):
        train(tiny_dataset, "yolov3-paddy-lite", out, epochs=3, batch_size=4, img_size=64,
              quiet=True)


def test_cli_recipe_flags(tiny_dataset, tmp_path, capsys) -> None:
    rc = main(["train", "--data", str(tiny_dataset), "--out", str(tmp_path / "a"),
               "--recipe", "sim", "--no-ema", "--assign", "single", "--epochs", "1",
               "--batch-size", "4", "--img-size", "64", "--val-images", "2", "--quiet"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["recipe"]["ema"] is False and summary["recipe"]["sim_loss"]["assign"] == "single"
    rc = main(["train", "--data", str(tiny_dataset), "--out", str(tmp_path / "b"),
               "--no-ema", "--epochs", "1", "--quiet"])
    assert rc == 2 and "--recipe paper: --ema" in capsys.readouterr().err
