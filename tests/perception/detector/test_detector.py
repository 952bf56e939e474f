"""Inference API, weights round trip and clear errors for bad weights files."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from perception.detector import Detector, build_model
from perception.detector.detector import bf16_supported
from perception.detector.letterbox import letterbox, letterbox_boxes, unletterbox_boxes
from perception.detector.weights import load_weights, save_weights
from perception.errors import InputError

NAMES = ["person", "water_buffalo"]


def _model_with_stats(name: str = "yolov3-paddy-lite", size: int = 128):
    torch.manual_seed(0)
    model = build_model(name, input_size=size).train()
    with torch.no_grad():
        model(torch.rand(2, 3, size, size))
    return model.eval()


def test_detector_outputs_per_image() -> None:
    det = Detector(_model_with_stats(), threads=2, conf_threshold=0.0)
    images = [np.random.default_rng(i).integers(0, 255, s, dtype=np.uint8)
              for i, s in enumerate([(100, 150, 3), (240, 120, 3), (128, 128, 3)])]
    out = det(images)
    assert len(out) == 3
    for img, res in zip(images, out, strict=True):
        assert res.dtype == np.float32 and res.ndim == 2 and res.shape[1] == 6
        assert len(res) > 0
        h, w = img.shape[:2]
        assert (res[:, [0, 2]] >= 0).all() and (res[:, [0, 2]] <= w).all()
        assert (res[:, [1, 3]] >= 0).all() and (res[:, [1, 3]] <= h).all()
        assert set(np.unique(res[:, 5])) <= {0.0, 1.0}
    assert det.detect(images[0]).shape == out[0].shape
    assert det(images[:0]) == []
    assert det.input_size == 128 and det.config_name == "yolov3-paddy-lite"
    assert det.class_names == ("person", "water_buffalo")


def test_letterbox_round_trip() -> None:
    img = np.zeros((120, 300, 3), np.uint8)
    boxed, info = letterbox(img, 160)
    assert boxed.shape == (160, 160, 3)
    boxes = np.array([[10, 20, 200, 110], [0, 0, 300, 120]], np.float32)
    back = unletterbox_boxes(letterbox_boxes(boxes, info), info)
    assert np.allclose(back, boxes, atol=0.5)


def test_save_reload_identical_outputs(tmp_path) -> None:
    model = _model_with_stats()
    path = tmp_path / "w.pt"
    save_weights(model, path, NAMES)
    a = Detector(model, class_names=NAMES)
    b = Detector.from_weights(path, threads=2)
    x = torch.rand(2, 3, 128, 128)
    assert torch.equal(a.raw(x), b.raw(x))
    img = np.random.default_rng(0).integers(0, 255, (90, 140, 3), dtype=np.uint8)
    a.conf_threshold = b.conf_threshold = 0.0
    assert np.array_equal(a.detect(img), b.detect(img))
    reloaded, info = load_weights(path)
    assert info["input_size"] == 128 and info["class_names"] == NAMES
    assert torch.equal(reloaded.anchors, model.anchors)


def _expect_input_error(path, **kwargs) -> str:
    with pytest.raises(InputError) as err:
        Detector.from_weights(path, **kwargs)
    assert str(path) in str(err.value)
    return str(err.value)


def test_bad_weights_files(tmp_path) -> None:
    _expect_input_error(tmp_path / "missing.pt")
    good = tmp_path / "good.pt"
    save_weights(_model_with_stats(), good, NAMES)
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    assert "truncated" in _expect_input_error(truncated)
    text = tmp_path / "text.pt"
    text.write_text("hello, not a weights file\n")
    _expect_input_error(text)
    other = tmp_path / "other.pt"
    torch.save({"state_dict": {}}, other)
    assert "format" in _expect_input_error(other)
    assert "config" in _expect_input_error(good, config="yolov3-lite")
    data = torch.load(good, weights_only=True)
    data["config"]["name"], data["config"]["head"] = "yolov3-lite", "standard"
    data["config"]["anchors"] = [[[10, 10]] * 3] * 3
    data["anchors"] = torch.ones(3, 3, 2)
    mismatched = tmp_path / "mismatched.pt"
    torch.save(data, mismatched)
    assert "state_dict" in _expect_input_error(mismatched)


def test_pickled_code_is_refused(tmp_path) -> None:
    class Evil:
        def __reduce__(self):
            return (print, ("pwned",))

    path = tmp_path / "evil.pt"
    torch.save({"format": "perception.detector.weights", "x": Evil()}, path)
    _expect_input_error(path)


def test_unknown_precision_is_a_clear_error() -> None:
    with pytest.raises(InputError, match="precision: 'fp16' is not one of fp32, bf16"):
        Detector(_model_with_stats(), precision="fp16")


@pytest.mark.skipif(not bf16_supported(), reason="this CPU has no native bfloat16")
def test_bf16_matches_fp32_and_leaves_the_model_alone() -> None:
    model = _model_with_stats()
    fp32 = Detector(model, conf_threshold=0.0)
    bf16 = Detector(model, conf_threshold=0.0, precision="bf16")
    assert next(model.parameters()).dtype == torch.float32  # the caller's model is untouched
    x = torch.rand(2, 3, 128, 128)
    a, b = fp32.raw(x), bf16.raw(x)
    assert b.dtype == torch.float32
    # boxes in input pixels and probabilities: bf16 keeps 8 bits of mantissa, so a few 1e-3
    # relative error survives the network; a wrong layer or cast would be off by far more
    assert (a[..., :4] - b[..., :4]).abs().max() < 0.02 * 128
    assert (a[..., 4:] - b[..., 4:]).abs().max() < 0.03


@pytest.mark.skipif(bf16_supported(), reason="this CPU has native bfloat16")
def test_bf16_is_refused_without_native_support() -> None:
    with pytest.raises(InputError, match="native bfloat16"):
        Detector(_model_with_stats(), precision="bf16")


def test_parse_input_size() -> None:
    from perception.detector.input_size import parse_input_size, size_text

    assert parse_input_size("512x384") == (512, 384)
    assert parse_input_size("416") == (416, 416) == parse_input_size(416)
    assert parse_input_size((320, 256)) == (320, 256)
    assert size_text(416, 416) == "416" and size_text(512, 384) == "512x384"
    for bad in ("500x384", "32", "x", "512x384x3", ""):
        with pytest.raises(InputError, match="--img-size"):
            parse_input_size(bad)


def test_letterbox_into_a_4_3_input_has_no_padding() -> None:
    image = np.zeros((480, 640, 3), np.uint8)
    boxed, info = letterbox(image, (512, 384))
    assert boxed.shape == (384, 512, 3)
    assert (info.scale, info.pad_x, info.pad_y) == (0.8, 0.0, 0.0)
    boxes = np.array([[100.0, 200.0, 150.0, 300.0]], np.float32)
    assert np.allclose(letterbox_boxes(boxes, info), [[80, 160, 120, 240]])
    assert np.allclose(unletterbox_boxes(letterbox_boxes(boxes, info), info), boxes)
    # the square input of the same width pads 64 px above and below
    _, square = letterbox(image, 512)
    assert (square.scale, square.pad_y) == (0.8, 64.0)
