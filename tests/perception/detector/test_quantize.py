"""``detector.precision int8``: the shipped int8 model belongs to the shipped weights, gives
their boxes closely, keeps the stem and the output convolutions float, and every wrong
combination is refused with a sentence naming the setting (needs the ``onnx`` extra)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("onnxruntime")
onnx = pytest.importorskip("onnx")

from perception import assets  # noqa: E402
from perception.boxes import iou_xyxy  # noqa: E402
from perception.build import (  # noqa: E402
    build_detector,
    default_config,
    detector_precision,
    detector_runtime,
)
from perception.detector.quantize import _float_ends, file_sha256, int8_path, quantize_int8  # noqa: E402
from perception.errors import InputError  # noqa: E402

WEIGHTS = assets.DETECTOR_WEIGHTS
SHIPPED_INT8 = int8_path(WEIGHTS)


def _scene(seed: int = 0) -> np.ndarray:
    """A paddy-like frame with two figures (the test in test_onnx_detector draws one)."""
    rng = np.random.default_rng(seed)
    img = np.full((480, 640, 3), (96, 104, 80), np.uint8)
    img[:180] = (170, 190, 215)
    img += rng.integers(0, 12, img.shape, dtype=np.uint8)
    img[200:330, 300:340] = (200, 60, 50)
    img[185:205, 305:335] = (190, 150, 120)
    img[220:300, 420:445] = (40, 70, 160)
    img[205:222, 423:442] = (190, 150, 120)
    return img


def _config(**kw) -> dict:
    return {**default_config()["detector"], "conf_threshold": 0.05, "threads": 1, **kw}


def test_the_int8_file_sits_beside_its_weights():
    assert int8_path(Path("/m/yolov3-paddy-lite.pt")) == Path("/m/yolov3-paddy-lite-int8.onnx")


@pytest.mark.skipif(not SHIPPED_INT8.is_file(), reason="no shipped int8 model")
def test_the_shipped_int8_model_is_made_from_the_shipped_weights():
    meta = {p.key: p.value for p in onnx.load(str(SHIPPED_INT8)).metadata_props}
    assert meta["precision"] == "int8"
    assert meta["source_sha256"] == file_sha256(WEIGHTS)
    assert meta["input_size"] == "512x384"
    nodes = onnx.load(str(SHIPPED_INT8)).graph.node
    ops = {n.op_type for n in nodes}
    assert "QuantizeLinear" in ops and "DequantizeLinear" in ops


@pytest.mark.skipif(not SHIPPED_INT8.is_file(), reason="no shipped int8 model")
def test_int8_boxes_follow_the_fp32_boxes():
    image = _scene()
    fp32 = build_detector(_config(runtime="onnxruntime"))(image)
    int8 = build_detector(_config(precision="int8", runtime="auto"))(image)
    strong = fp32[fp32[:, 4] > 0.3]
    assert len(strong) >= 1
    iou = iou_xyxy(strong[:, :4], int8[:, :4])
    assert (iou.max(axis=1) > 0.9).all()  # each confident fp32 box has an int8 twin
    best = int8[iou.argmax(axis=1)]
    assert np.abs(best[:, 4] - strong[:, 4]).max() < 0.1  # scores close


def test_auto_means_onnxruntime_here_and_torch_where_it_cannot():
    assert detector_runtime("auto") == "onnxruntime"
    assert detector_runtime("auto", "bf16") == "torch"
    assert detector_runtime("auto", "fp32", "cuda") == "torch"
    assert detector_runtime("torch", "fp32") == "torch"
    with pytest.raises(InputError, match="detector.runtime"):
        detector_runtime("tensorrt")


def test_auto_precision_is_int8_only_where_the_weights_own_int8_model_runs(tmp_path):
    assert default_config()["detector"]["precision"] == "auto"
    for explicit in ("fp32", "bf16", "int8"):  # a named precision is itself
        assert detector_precision(explicit, "onnxruntime", WEIGHTS) == explicit
    assert detector_precision("auto", "torch", WEIGHTS) == "fp32"
    mine = tmp_path / "mine.pt"
    shutil.copy(WEIGHTS, mine)
    assert detector_precision("auto", "onnxruntime", mine) == "fp32"  # no int8 beside it
    if not SHIPPED_INT8.is_file():
        return
    assert detector_precision("auto", "onnxruntime", WEIGHTS) == "int8"
    assert detector_precision("auto", "onnxruntime", WEIGHTS, (512, 384)) == "int8"
    assert detector_precision("auto", "onnxruntime", WEIGHTS, (640, 480)) == "fp32"
    other = tmp_path / "other.pt"
    other.write_bytes(WEIGHTS.read_bytes() + b"\0")
    shutil.copy(SHIPPED_INT8, int8_path(other))  # an int8 model of other weights: float
    assert detector_precision("auto", "onnxruntime", other) == "fp32"
    int8_path(mine).write_bytes(b"not onnx")  # an unreadable one: float too
    assert detector_precision("auto", "onnxruntime", mine) == "fp32"


def test_int8_under_torch_is_refused():
    with pytest.raises(InputError, match="int8: runs under onnxruntime only"):
        build_detector(_config(precision="int8", runtime="torch"))


def test_weights_without_an_int8_model_name_the_command_that_makes_it(tmp_path):
    weights = tmp_path / "mine.pt"
    shutil.copy(WEIGHTS, weights)
    with pytest.raises(InputError) as err:
        build_detector(_config(precision="int8", runtime="onnxruntime", weights=str(weights)))
    text = str(err.value)
    assert "mine-int8.onnx" in text and "perception export onnx" in text and "--int8" in text


@pytest.mark.skipif(not SHIPPED_INT8.is_file(), reason="no shipped int8 model")
def test_an_int8_model_of_other_weights_is_refused(tmp_path):
    weights = tmp_path / "other.pt"
    weights.write_bytes(WEIGHTS.read_bytes() + b"\0")  # same network, other bytes
    shutil.copy(SHIPPED_INT8, int8_path(weights))
    with pytest.raises(InputError, match="quantized from other weights"):
        build_detector(_config(precision="int8", runtime="onnxruntime", weights=str(weights)))


def test_quantize_keeps_the_stem_and_the_output_convolutions_float(tmp_path):
    """A tiny calibration set of two synthetic images: the quantized graph's ends are float
    and the file records its source and calibration."""
    from tests.perception.detector.conftest import make_dataset

    data = make_dataset(tmp_path / "data", n=2, size=(120, 160))
    out = quantize_int8(WEIGHTS, tmp_path / "m-int8.onnx", [str(data)], images=2)
    model = onnx.load(str(out))
    meta = {p.key: p.value for p in model.metadata_props}
    assert meta["source_sha256"] == file_sha256(WEIGHTS) and '"images": 2' in meta["calibration"]
    by_name = {n.name: n for n in model.graph.node}
    for name in ("/model/backbone/stem/stem.0/Conv", "/model/head/pred16/Conv",
                 "/model/head/pred32/Conv"):
        producers = {o: n for n in model.graph.node for o in n.output}
        weight = by_name[name].input[1]
        # a float conv reads its weight as an initializer, not through a DequantizeLinear
        assert weight not in producers or producers[weight].op_type != "DequantizeLinear"
    assert len(_float_ends(model.graph)) >= 3


def test_int8_without_calibration_is_refused(capsys):
    from perception.cli import main

    code = main(["export", "onnx", "--weights", str(WEIGHTS), "--out", "/tmp/never.onnx",
                 "--int8"])
    assert code == 2
    assert "--calibrate" in capsys.readouterr().err
