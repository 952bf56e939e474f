"""``--detector onnx:FILE.onnx``: the exported model gives the built-in detector's boxes;
models of any other layout are refused with a clear error (needs the ``onnx`` extra)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("onnxruntime")
onnx = pytest.importorskip("onnx")

from perception import assets  # noqa: E402
from perception.build import build_detector, default_config  # noqa: E402
from perception.detector import Detector  # noqa: E402
from perception.detector.export import export_onnx  # noqa: E402
from perception.detector.letterbox import letterbox, to_tensor_batch  # noqa: E402
from perception.detector.onnx_detector import OnnxDetector  # noqa: E402
from perception.errors import InputError  # noqa: E402

WEIGHTS = assets.DETECTOR_WEIGHTS


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    if not WEIGHTS.is_file():
        pytest.skip("no shipped detector weights")
    return export_onnx(WEIGHTS, tmp_path_factory.mktemp("onnx") / "lite.onnx")


def _image(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    img = np.full((480, 640, 3), (96, 104, 80), np.uint8)
    img[:180] = (170, 190, 215)  # sky
    img += rng.integers(0, 12, img.shape, dtype=np.uint8)
    img[200:330, 300:340] = (200, 60, 50)  # a figure in red clothes
    img[185:205, 305:335] = (190, 150, 120)
    return img


def test_the_exported_model_matches_the_network_it_came_from(exported):
    det = Detector.from_weights(WEIGHTS, threads=1)
    onnx_det = OnnxDetector(exported, threads=1)
    assert onnx_det.input_size == det.input_size and onnx_det.num_classes == 2
    assert onnx_det.input_height == det.input_height
    import torch

    batch = to_tensor_batch([letterbox(_image(), (det.input_size, det.input_height))[0]])
    ref = det.raw(torch.from_numpy(batch)).numpy()[0]
    got = onnx_det._run(batch)[0]
    assert np.abs(got[:, :4] - ref[:, :4]).max() < 0.05  # px, input pixels
    assert np.abs(got[:, 4:] - ref[:, 4:]).max() < 1e-4  # objectness, class probabilities


def test_detect_gives_the_builtin_boxes(exported):
    config = default_config()["detector"]
    builtin = build_detector({**config, "precision": "fp32", "conf_threshold": 0.05,
                              "threads": 1})
    via_onnx = build_detector({**config, "kind": f"onnx:{exported}", "conf_threshold": 0.05,
                               "threads": 1})
    for seed in range(3):
        a, b = builtin(_image(seed)), via_onnx(_image(seed))
        assert a.shape == b.shape
        if len(a):
            assert np.abs(a[:, :4] - b[:, :4]).max() < 0.5
            assert np.abs(a[:, 4] - b[:, 4]).max() < 1e-3 and np.array_equal(a[:, 5], b[:, 5])


def _model(path: Path, in_shape, out_shape, op: str = "Identity") -> Path:
    from onnx import TensorProto, helper

    x = helper.make_tensor_value_info("x", TensorProto.FLOAT, in_shape)
    y = helper.make_tensor_value_info("y", TensorProto.FLOAT, out_shape)
    nodes = [helper.make_node(op, ["x"], ["y"])]
    model = helper.make_model(helper.make_graph(nodes, "g", [x], [y]),
                              opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    onnx.save(model, path)
    return path


@pytest.mark.parametrize("in_shape, out_shape, words", [
    ([1, 3, 64, 64], [1, 3, 64, 64], ["output 'y' has shape [1, 3, 64, 64]", "(1, N, 5 + C)"]),
    ([1, 1, 64, 64], [1, 1, 64, 64], ["input 'x'", "(B, 3, H, W)"]),
    ([1, 3, 48, 64], [1, 3, 48, 64], ["64x48", "multiple of 32"]),
    ([1, 3, 64, 5], [1, 3, 64, 5], ["5x64", "multiple of 32"]),
])
def test_other_layouts_are_refused(tmp_path, in_shape, out_shape, words):
    path = _model(tmp_path / "other.onnx", in_shape, out_shape)
    with pytest.raises(InputError) as err:
        OnnxDetector(path)
    message = str(err.value)
    assert message.startswith(f"detector.kind onnx:{path}: ") and "docs/plugins.md" in message
    assert all(w in message for w in words), message


def test_a_file_that_is_not_onnx_is_refused(tmp_path):
    junk = tmp_path / "weights.onnx"
    junk.write_bytes(b"not a model")
    with pytest.raises(InputError, match="not a model onnxruntime can load"):
        OnnxDetector(junk)
    with pytest.raises(InputError, match="no such file"):
        OnnxDetector(tmp_path / "missing.onnx")


def test_a_4_3_model_exports_and_runs_at_its_shape(tmp_path):
    """Weights trained at 128x96 export at that shape; the ONNX detector letterboxes to it."""
    import torch

    from perception.detector import build_model
    from perception.detector.weights import save_weights

    torch.manual_seed(0)
    model = build_model("yolov3-paddy-lite", input_size=128, input_height=96).eval()
    save_weights(model, tmp_path / "rect.pt", ["person", "water_buffalo"])
    path = export_onnx(tmp_path / "rect.pt", tmp_path / "rect.onnx")
    det = Detector.from_weights(tmp_path / "rect.pt", threads=1)
    onnx_det = OnnxDetector(path, threads=1)
    assert (onnx_det.input_size, onnx_det.input_height) == (128, 96)
    meta = onnx.load(str(path)).metadata_props
    assert {p.key: p.value for p in meta}["input_size"] == "128x96"
    batch = to_tensor_batch([letterbox(_image(), (128, 96))[0]])
    ref = det.raw(torch.from_numpy(batch)).numpy()[0]
    got = onnx_det._run(batch)[0]
    assert got.shape == ref.shape == (3 * (4 * 3 + 8 * 6), 7)
    assert np.abs(got[:, 4:] - ref[:, 4:]).max() < 1e-4
