"""Training through the CLI, resuming after a kill, anchors and export (the benchmark:
test_bench.py)."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import torch

from perception.cli import main
from perception.detector import Detector
from perception.detector.train import train
from perception.detector.weights import load_weights
from perception.errors import InputError

FAST = ["--img-size", "64", "--batch-size", "2", "--steps-per-epoch", "2", "--quiet"]


def test_cli_train_writes_outputs(tiny_dataset, tmp_path, capsys) -> None:
    out = tmp_path / "run"
    rc = main(["train", "--data", str(tiny_dataset), "--config", "yolov3-paddy-lite",
               "--out", str(out), "--epochs", "2", *FAST])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    for name in ("best.pt", "last.pt", "history.csv", "loss.png", "summary.json"):
        assert (out / name).is_file(), name
    assert (out / "loss.png").read_bytes()[:4] == b"\x89PNG"
    rows = list(csv.DictReader((out / "history.csv").open()))
    assert [r["epoch"] for r in rows] == ["1", "2"]
    assert {"val_output_0_loss", "val_output_1_loss", "train_bbox", "lr"} <= set(rows[0])
    assert summary["best_epoch"] in (1, 2) and set(summary["best_val_per_scale"]) == {
        "output_0_loss", "output_1_loss"}
    det = Detector.from_weights(out / "best.pt", config="yolov3-paddy-lite")
    assert det.input_size == 64
    assert det.detect(np.zeros((50, 70, 3), np.uint8)).shape[1] == 6


def test_train_resumes_from_checkpoint(tiny_dataset, tmp_path) -> None:
    out = tmp_path / "run"
    opts = dict(img_size=64, batch_size=2, max_batches=1, quiet=True)
    first = train(tiny_dataset, "yolov3-paddy-lite", out, epochs=1, **opts)
    assert first["resumed_from"] is None and first["epochs_run"] == 1
    row1 = (out / "history.csv").read_text().splitlines()[1]
    second = train(tiny_dataset, "yolov3-paddy-lite", out, epochs=2, **opts)
    assert second["resumed_from"] == 1 and second["epochs_run"] == 2
    lines = (out / "history.csv").read_text().splitlines()
    assert lines[1] == row1 and len(lines) == 3
    with pytest.raises(InputError, match="checkpoint"):
        train(tiny_dataset, "yolov3-lite", out, epochs=3, **opts)
    # another split would validate on other images: refused, and nothing is overwritten
    with pytest.raises(InputError, match="--split-block 1, not 2"):
        train(tiny_dataset, "yolov3-paddy-lite", out, epochs=3, split_block=2, **opts)
    assert (out / "history.csv").read_text().splitlines() == lines


def test_transfer_init(tiny_dataset, tmp_path) -> None:
    src = tmp_path / "src"
    train(tiny_dataset, "yolov3-paddy-lite", src, epochs=1, img_size=64, max_batches=1, quiet=True)
    s = train(tiny_dataset, "yolov3-lite", tmp_path / "dst", epochs=1, img_size=64, max_batches=1,
              quiet=True, init=str(src / "best.pt"))
    assert s["epochs_run"] == 1
    assert Detector.from_weights(src / "last.pt").config_name == "yolov3-paddy-lite"


def test_fine_tuning_keeps_the_init_anchors(tiny_dataset, tmp_path) -> None:
    src = tmp_path / "src"
    train(tiny_dataset, "yolov3-paddy-lite", src, epochs=1, img_size=64, max_batches=1,
          quiet=True, anchors="config")
    opts = dict(epochs=1, img_size=64, max_batches=1, quiet=True, init=str(src / "best.pt"))
    train(tiny_dataset, "yolov3-paddy-lite", tmp_path / "ft", anchors="init", **opts)
    source = load_weights(src / "best.pt")[0].anchors
    tuned = load_weights(tmp_path / "ft" / "best.pt")[0].anchors
    assert torch.equal(source, tuned)
    train(tiny_dataset, "yolov3-paddy-lite", tmp_path / "ft96", anchors="init",
          **{**opts, "img_size": 96})  # kept in pixels at a new input size: the copied
    assert torch.equal(load_weights(tmp_path / "ft96" / "best.pt")[0].anchors, source)  # offsets fit them
    train(tiny_dataset, "yolov3-paddy-lite", tmp_path / "ft96s", anchors="init-scaled",
          **{**opts, "img_size": 96})  # the old behaviour, to remake older files
    assert torch.allclose(load_weights(tmp_path / "ft96s" / "best.pt")[0].anchors, source * 1.5)
    with pytest.raises(InputError, match="scales"):  # a 3-scale model's anchors
        train(tiny_dataset, "yolov3-lite", tmp_path / "bad", anchors="init", **opts)
    with pytest.raises(InputError, match="needs --init"):
        train(tiny_dataset, "yolov3-paddy-lite", tmp_path / "none", epochs=1, img_size=64,
              anchors="init", quiet=True)


@pytest.mark.slow
def test_killed_training_resumes(tiny_dataset, tmp_path) -> None:
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "perception.cli", "train", "--data", str(tiny_dataset),
           "--out", str(out), "--epochs", "1000", "--img-size", "64", "--batch-size", "2", "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 90
        while not (out / "last.pt").exists() and time.time() < deadline:
            time.sleep(0.2)
        time.sleep(0.5)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    done = torch.load(out / "last.pt", weights_only=True)["epoch"]
    assert done >= 1
    s = train(tiny_dataset, "yolov3-paddy-lite", out, epochs=done + 1, img_size=64, batch_size=2,
              quiet=True)
    assert s["resumed_from"] == done and s["epochs_run"] == done + 1 or s["stopped_early"]


def test_cli_bad_input_exits_2(tmp_path, capsys) -> None:
    assert main(["train", "--data", str(tmp_path / "nope"), "--out", str(tmp_path / "o")]) == 2
    assert "dataset.yaml" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
    assert main(["export", "onnx", "--weights", str(tmp_path / "w.pt"), "--out",
                 str(tmp_path / "m.onnx")]) == 2


def test_anchors_cli(tiny_dataset, capsys) -> None:
    assert main(["anchors", str(tiny_dataset), "--k", "6"]) == 0
    text = capsys.readouterr().out
    assert "mean best IoU" in text and "scale 13x13" in text and "scale 26x26" in text
    assert main(["anchors", str(tiny_dataset), "--k", "500"]) == 2


def test_export_onnx_matches_torch(tmp_path) -> None:
    pytest.importorskip("onnx")
    ort = pytest.importorskip("onnxruntime")
    from perception.detector import build_model
    from perception.detector.weights import save_weights

    model = build_model("yolov3-paddy-lite", input_size=96).eval()
    save_weights(model, tmp_path / "w.pt", ["person", "water_buffalo"])
    assert main(["export", "onnx", "--weights", str(tmp_path / "w.pt"), "--out",
                 str(tmp_path / "m.onnx")]) == 0
    x = torch.rand(2, 3, 96, 96)
    with torch.no_grad():
        ref = model.predict(x).numpy()
    sess = ort.InferenceSession(str(tmp_path / "m.onnx"), providers=["CPUExecutionProvider"])
    got = sess.run(None, {"images": x.numpy()})[0]
    assert got.shape == ref.shape
    assert np.abs(got - ref).max() <= 1e-4 * max(1.0, float(np.abs(ref).max()))
    assert np.abs(got[..., 4:] - ref[..., 4:]).max() <= 1e-4
    assert sess.get_modelmeta().custom_metadata_map["config"] == "yolov3-paddy-lite"


def test_rectangular_input_trains_resumes_and_loads(tiny_dataset, tmp_path) -> None:
    """A 4:3 input (``--img-size 128x96``): the weights keep both sides, the detector runs at
    them by default, and a checkpoint of one shape refuses another."""
    out = tmp_path / "rect"
    s = train(tiny_dataset, "yolov3-paddy-lite", out, epochs=1, img_size="128x96",
              batch_size=2, max_batches=1, quiet=True, recipe="sim")
    assert (s["img_size"], s["img_height"]) == (128, 96)
    model, info = load_weights(out / "best.pt")
    assert model.input_wh == (128, 96) and info["input_height"] == 96
    maps = model(torch.zeros(1, 3, 96, 128))
    assert [tuple(m.shape[-2:]) for m in maps] == [(3, 4), (6, 8)]
    det = Detector.from_weights(out / "best.pt")
    assert (det.input_size, det.input_height) == (128, 96)
    assert det.detect(np.zeros((480, 640, 3), np.uint8)).shape[1] == 6
    with pytest.raises(InputError, match="at 128x96 px, not 'yolov3-paddy-lite' at 128 px"):
        train(tiny_dataset, "yolov3-paddy-lite", out, epochs=2, img_size=128, batch_size=2,
              max_batches=1, quiet=True, recipe="sim")
    again = train(tiny_dataset, "yolov3-paddy-lite", out, epochs=2, img_size=(128, 96),
                  batch_size=2, max_batches=1, quiet=True, recipe="sim")
    assert again["resumed_from"] == 1


def test_cli_rejects_a_bad_img_size(tiny_dataset, tmp_path, capsys) -> None:
    for bad in ("500x384", "512x", "big"):
        out = tmp_path / f"o-{bad}"
        assert main(["train", "--data", str(tiny_dataset), "--out", str(out),
                     "--img-size", bad, "--quiet"]) == 2
        assert "--img-size" in capsys.readouterr().err
        assert not (out / "last.pt").exists()
