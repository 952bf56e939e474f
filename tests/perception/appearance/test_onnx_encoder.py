"""``encoder.runtime onnxruntime``: the same descriptors as torch, exported once per file,
bad values refused; ``perception bench encoder`` prints its keys."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from perception import assets, build
from perception.appearance.encoder import AppearanceEncoder
from perception.build import build_encoder, merge_config
from perception.cli import main as perception_main
from perception.errors import InputError

pytest.importorskip("onnxruntime")
pytest.importorskip("onnx")

SHIPPED = assets.ENCODER_WEIGHTS
needs_shipped = pytest.mark.skipif(not SHIPPED.is_file(), reason="no shipped encoder weights")


def _cfg(runtime: str, weights: Path | None = None) -> dict:
    return {"kind": "cnn", "weights": None if weights is None else str(weights),
            "threads": 1, "runtime": runtime, "options": {}}


def _frame_and_boxes() -> tuple[np.ndarray, np.ndarray]:
    """A frame of colour blobs and texture; boxes small, large, on the edge and outside."""
    import cv2

    rng = np.random.default_rng(3)
    frame = cv2.GaussianBlur(rng.integers(0, 256, (480, 640, 3), dtype=np.uint8), (9, 9), 4)
    for _ in range(12):
        x, y = rng.integers(0, 600), rng.integers(0, 440)
        cv2.rectangle(frame, (int(x), int(y)), (int(x) + 30, int(y) + 70),
                      tuple(int(c) for c in rng.integers(0, 256, 3)), -1)
    boxes = np.array([[100.3, 200.7, 110.1, 224.2], [300.5, 180.2, 318.9, 226.4],
                      [450.0, 150.0, 490.0, 250.0], [-10.0, 400.0, 20.0, 490.0],
                      [700.0, 10.0, 760.0, 90.0], [0.0, 0.0, 640.0, 480.0]])
    return frame, boxes


@needs_shipped
def test_onnxruntime_matches_torch_to_1e4_cosine_and_exports_once(monkeypatch) -> None:
    frame, boxes = _frame_and_boxes()
    torch_enc, name = build_encoder(_cfg("torch"))
    onnx_enc, onnx_name = build_encoder(_cfg("onnxruntime"))
    assert name == onnx_name == "AppearanceEncoder"
    a, b = torch_enc(frame, boxes), onnx_enc(frame, boxes)
    assert a.shape == b.shape == (6, 128) and b.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(b, axis=1), 1.0, rtol=1e-5)
    assert np.min(np.sum(a * b, axis=1)) > 1 - 1e-4
    for n in (0, 1, 6, 2):  # the crop batch grows and shrinks between frames
        assert np.min(np.sum(torch_enc(frame, boxes[:n]) * onnx_enc(frame, boxes[:n]),
                             axis=1), initial=1.0) > 1 - 1e-4
    assert onnx_enc(frame, np.zeros((0, 4))).shape == (0, 128)

    def no_second_export(*_a, **_k):
        raise AssertionError("exported twice")

    monkeypatch.setattr("perception.appearance.onnx_encoder.export_encoder_onnx",
                        no_second_export)
    again, _ = build_encoder(_cfg("onnxruntime"))
    np.testing.assert_array_equal(again(frame, boxes), b)


def test_bad_runtime_and_missing_onnxruntime_are_input_errors(tmp_path, monkeypatch) -> None:
    with pytest.raises(InputError, match="encoder.runtime"):
        merge_config({"encoder": {"runtime": "tensorrt"}})
    assert merge_config({})["encoder"]["runtime"] == "auto"
    weights = tmp_path / "tiny.pt"
    AppearanceEncoder.new({"input_hw": [32, 16], "widths": [4, 8, 8], "dim": 8}).save(weights)
    with pytest.raises(InputError, match="encoder.runtime: 'tensorrt'"):
        build_encoder(_cfg("tensorrt", weights))
    monkeypatch.setattr(build, "_EXPORTED", {})
    monkeypatch.setitem(sys.modules, "onnxruntime", None)
    with pytest.raises(InputError, match="onnxruntime is not installed"):
        build_encoder(_cfg("onnxruntime", weights))
    # auto: torch where onnxruntime cannot be imported
    assert build.encoder_runtime("auto") == "torch"
    assert build.detector_runtime("auto") == "torch"
    assert type(build_encoder(_cfg("auto", weights))[0]).__name__ == "AppearanceEncoder"


def test_a_foreign_onnx_file_is_refused(tmp_path) -> None:
    from perception.appearance.onnx_encoder import OnnxAppearanceEncoder

    (tmp_path / "junk.onnx").write_bytes(b"not a model")
    with pytest.raises(InputError, match="junk.onnx"):
        OnnxAppearanceEncoder(tmp_path / "junk.onnx")
    with pytest.raises(InputError, match="no such"):
        OnnxAppearanceEncoder(tmp_path / "absent.onnx")


def test_bench_encoder_prints_its_keys(tmp_path, monkeypatch, capsys) -> None:
    weights = tmp_path / "tiny.pt"
    AppearanceEncoder.new({"input_hw": [32, 16], "widths": [4, 8, 8], "dim": 8}).save(weights)
    monkeypatch.setattr(assets, "ENCODER_WEIGHTS", weights)
    out = tmp_path / "bench.json"
    assert perception_main(["bench", "encoder", "--crops", "2", "--rounds", "2",
                            "--repeats", "2", "--json", str(out)]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads(out.read_text())
    assert {"ms_per_frame", "ratio", "crops", "threads", "rounds", "goal_le_2ms"} <= set(printed)
    assert set(printed["ms_per_frame"]) == {"torch", "onnxruntime"}
    assert printed["crops"] == 2 and printed["rounds"] == 2 and printed["threads"] == 1
    assert isinstance(printed["goal_le_2ms"], bool) and printed["ratio"] > 0
    assert printed["cosine_min"] > 1 - 1e-4
    assert set(printed["split_ms"]["torch"]) == {"crop_resize", "preprocess", "network"}


@pytest.mark.parametrize("flag", [["--crops", "0"], ["--crops", "x"], ["--rounds", "0"]])
def test_bench_encoder_refuses_bad_counts(flag, capsys) -> None:
    assert perception_main(["bench", "encoder", *flag]) == 2
    err = capsys.readouterr().err
    assert flag[0] in err and "Traceback" not in err


@pytest.mark.slow
@needs_shipped
def test_real_crops_same_descriptors_and_same_reid_scores(tmp_path) -> None:
    """Look-alike crops rendered by the simulator: descriptors within 1e-4 cosine and the
    re-ID scores of both runtimes equal."""
    from paddysim.cli import main as paddysim_main
    from perception.appearance.encoder_eval import evaluate_encoders, read_crops
    from perception.appearance.encoder_train import index_crops

    assert paddysim_main(["dataset", "--images", "6", "--crops", "--lookalikes", "--seed",
                          "5001", "--out", str(tmp_path / "ds"), "--quiet"]) == 0
    crops = tmp_path / "ds" / "crops"
    images, boxes = read_crops(index_crops(crops))
    torch_enc, _ = build_encoder(_cfg("torch"))
    onnx_enc, _ = build_encoder(_cfg("onnxruntime"))
    cos = [float(np.sum(torch_enc(im, b[None]) * onnx_enc(im, b[None])))
           for im, b in zip(images, boxes, strict=True)]
    assert len(cos) >= 6 and min(cos) > 1 - 1e-4
    rows = {r: evaluate_encoders(crops, ["cnn"], runtime=r)[0] for r in ("torch", "onnxruntime")}
    for scope in ("scene", "all"):
        assert round(rows["torch"][scope]["mAP"], 3) == round(rows["onnxruntime"][scope]["mAP"], 3)
