"""A wider network started from a narrower one's weights computes the same function."""

from __future__ import annotations

import dataclasses

import pytest
import torch

from perception.detector.configs import get_config
from perception.detector.model import YOLOv3, build_model
from perception.detector.train import _transfer, train
from perception.detector.weights import load_weights
from perception.detector.widen import is_wider, widen_into


def _randomised(model: YOLOv3, seed: int = 0) -> YOLOv3:
    """Give every BatchNorm non-trivial statistics and affine terms, so that a wrongly
    placed channel changes the output."""
    gen = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for mod in model.modules():
            if isinstance(mod, torch.nn.BatchNorm2d):
                n = mod.num_features
                mod.running_mean.copy_(torch.randn(n, generator=gen) * 0.1)
                mod.running_var.copy_(torch.rand(n, generator=gen) + 0.5)
                mod.weight.copy_(torch.rand(n, generator=gen) + 0.5)
                mod.bias.copy_(torch.randn(n, generator=gen) * 0.1)
    return model


def _pair(narrow_name: str, **wide_fields) -> tuple[YOLOv3, YOLOv3]:
    torch.manual_seed(0)
    narrow_cfg = dataclasses.replace(get_config(narrow_name), depth=0.2)
    narrow = _randomised(build_model(narrow_cfg, input_size=64))
    wide = build_model(dataclasses.replace(narrow_cfg, **wide_fields), input_size=64)
    return narrow, wide


@pytest.mark.parametrize("narrow_name, fields", [
    ("yolov3-paddy-lite", {"deep_width": 0.375}),  # the shipped wide config's layout
    ("yolov3-lite", {"deep_width": 0.5}),  # the standard head's two concatenations
    ("yolov3-paddy-lite", {"width": 0.375}),  # every stage, the stem included
])
def test_widened_model_computes_the_narrow_function(narrow_name, fields) -> None:
    narrow, wide = _pair(narrow_name, **fields)
    assert is_wider(wide, narrow)
    n_modules = widen_into(wide, narrow)
    assert n_modules == sum(isinstance(m, (torch.nn.Conv2d, torch.nn.BatchNorm2d))
                            for m in narrow.modules())
    x = torch.rand(2, 3, 64, 64)
    for mode in ("eval", "train"):
        getattr(narrow, mode)()
        getattr(wide, mode)()
        with torch.no_grad():
            ref, got = narrow(x), wide(x)
        for r, g in zip(ref, got, strict=True):
            assert g.shape == r.shape
            assert torch.allclose(g, r, atol=1e-4, rtol=1e-4), mode


def test_new_capacity_comes_into_use_after_one_step() -> None:
    narrow, wide = _pair("yolov3-paddy-lite", deep_width=0.375)
    widen_into(wide, narrow)
    conv = wide.head.conv32[0]  # reads the widened reduce32; its old filters start at zero there
    old_out, old_in = narrow.head.conv32[0].weight.shape[:2]
    assert conv.weight[:old_out, old_in:].abs().max() == 0
    opt = torch.optim.SGD(wide.parameters(), lr=0.1)
    loss = sum(m.square().mean() for m in wide(torch.rand(2, 3, 64, 64)))
    loss.backward()
    opt.step()
    assert conv.weight[:old_out, old_in:].abs().max() > 0


def test_predictor_of_other_classes_is_not_widened() -> None:
    narrow, _ = _pair("yolov3-paddy-lite")
    cfg = dataclasses.replace(get_config("yolov3-paddy-lite"), depth=0.2, num_classes=3,
                              deep_width=0.375)
    other = build_model(cfg, input_size=64)
    before = other.head.pred32.weight.clone()
    assert not is_wider(other, narrow)  # classes differ: not a wider copy of the same model
    widen_into(other, narrow)
    assert torch.equal(other.head.pred32.weight, before)


def test_train_wide_from_a_lite_file(tiny_dataset, tmp_path) -> None:
    opts = dict(img_size=64, batch_size=2, max_batches=1, quiet=True, epochs=1)
    train(tiny_dataset, "yolov3-paddy-lite", tmp_path / "narrow", **opts)
    narrow = load_weights(tmp_path / "narrow" / "best.pt")[0]
    train(tiny_dataset, "yolov3-paddy-lite-wide", tmp_path / "wide",
          init=str(tmp_path / "narrow" / "best.pt"), lr=0.0, **opts)
    wide = load_weights(tmp_path / "wide" / "best.pt")[0]
    assert wide.config.name == "yolov3-paddy-lite-wide" and wide.config.deep_width == 0.375
    assert wide.head.conv32[0].out_channels == 3 * narrow.head.conv32[0].out_channels // 2
    # at lr 0 the weights are the widened start; BatchNorm statistics moved in training
    # mode, so compare the raw maps of the copied filters at train mode on one batch
    narrow.train(), wide.train()
    x = torch.rand(2, 3, 64, 64)
    with torch.no_grad():
        for r, g in zip(narrow(x), wide(x), strict=True):
            assert torch.allclose(g, r, atol=1e-4, rtol=1e-4)


def test_transfer_keeps_exact_copies_for_equal_models() -> None:
    narrow, _ = _pair("yolov3-paddy-lite")
    same = build_model(narrow.config, input_size=64)
    assert not is_wider(same, narrow)
    assert _transfer(same, narrow) == len([k for k in narrow.state_dict() if k != "anchors"])


def test_backbone_only_init_leaves_the_head_fresh() -> None:
    narrow, _ = _pair("yolov3-paddy-lite")
    torch.manual_seed(1)
    fresh = build_model(narrow.config, input_size=64)
    head_before = {k: v.clone() for k, v in fresh.state_dict().items() if k.startswith("head.")}
    n = _transfer(fresh, narrow, "backbone")
    state, src = fresh.state_dict(), narrow.state_dict()
    assert n == sum(k.startswith("backbone.") for k in src)
    assert all(torch.equal(state[k], src[k]) for k in src if k.startswith("backbone."))
    assert all(torch.equal(state[k], v) for k, v in head_before.items())


def test_init_parts_is_checked(tiny_dataset, tmp_path) -> None:
    from perception.errors import InputError

    with pytest.raises(InputError, match="--init-parts backbone: needs --init"):
        train(tiny_dataset, "yolov3-lite", tmp_path / "x", init_parts="backbone", epochs=1,
              img_size=64, quiet=True)
    with pytest.raises(InputError, match="choose one of all, backbone"):
        train(tiny_dataset, "yolov3-lite", tmp_path / "x", init_parts="head", epochs=1,
              img_size=64, quiet=True, init="x.pt")
