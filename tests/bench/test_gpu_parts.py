"""The pieces of the GPU job that need no GPU: weights small enough to come back, the
slim pybullet wheel, the job's parameters and its refusal of a missing GPU."""

from __future__ import annotations

import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))

import gpu_job  # noqa: E402
import pack_weights  # noqa: E402
import slim_wheel  # noqa: E402

from perception.detector import Detector, build_model  # noqa: E402
from perception.detector.detector import check_device  # noqa: E402
from perception.detector.weights import load_weights, save_weights  # noqa: E402
from perception.errors import InputError  # noqa: E402


def test_pack_keeps_a_small_file_whole_and_splits_a_large_one_as_int8(tmp_path) -> None:
    torch.manual_seed(0)
    model = build_model("yolov3-paddy-lite", input_size=64)
    src = tmp_path / "w.pt"
    save_weights(model, src, ["person", "water_buffalo"])
    whole = pack_weights.pack(src, tmp_path / "a", "lite")
    assert whole == {"files": ["lite.pt"], "int8": False, "bytes": src.stat().st_size}
    parts = pack_weights.pack(src, tmp_path / "b", "lite", part_bytes=2**19)
    assert parts["int8"] and len(parts["files"]) >= 2
    assert all((tmp_path / "b" / f).stat().st_size <= 2**19 for f in parts["files"])
    assert parts["bytes"] < 0.3 * src.stat().st_size  # int8 kernels: a quarter of float32
    back = pack_weights.unpack([tmp_path / "b" / f for f in parts["files"]], tmp_path / "back.pt")
    restored, _ = load_weights(back, expected_config="yolov3-paddy-lite")
    ref = model.state_dict()
    for name, value in restored.state_dict().items():
        if value.ndim == 4:  # within half an int8 step of each output channel's scale
            step = ref[name].abs().amax(dim=(1, 2, 3), keepdim=True) / 127
            assert ((value - ref[name]).abs() <= step / 2 + 1e-7).all(), name
        else:
            assert torch.equal(value, ref[name]), name
    image = np.random.default_rng(0).integers(0, 255, (96, 128, 3), dtype=np.uint8)
    assert Detector.from_weights(back, conf_threshold=0.0).detect(image).shape[1] == 6


def test_unpack_refuses_what_is_not_a_packed_file(tmp_path) -> None:
    torch.save({"format": "other"}, tmp_path / "y.int8.part00")
    with pytest.raises(ValueError, match="not a packed weights file"):
        pack_weights.unpack([tmp_path / "y.int8.part00"], tmp_path / "out.pt")


def test_slim_wheel_keeps_the_modules_and_writes_a_record(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(slim_wheel.shutil, "which", lambda name: None)  # no strip: bytes as is
    wheel = tmp_path / "pybullet-3.2.7-cp312-cp312-linux_x86_64.whl"
    with zipfile.ZipFile(wheel, "w") as z:
        for name in ("pybullet.cpython-312-x86_64-linux-gnu.so",
                     "eglRenderer.cpython-312-x86_64-linux-gnu.so",
                     "pybullet_data/plane.urdf", "pybullet_envs/__init__.py",
                     "pybullet-3.2.7.dist-info/METADATA", "pybullet-3.2.7.dist-info/RECORD"):
            z.writestr(name, f"bytes of {name}")
    slim = slim_wheel.slim(wheel, tmp_path / "out")
    with zipfile.ZipFile(slim) as z:
        names = set(z.namelist())
        record = z.read("pybullet-3.2.7.dist-info/RECORD").decode()
    assert names == {"pybullet.cpython-312-x86_64-linux-gnu.so",
                     "eglRenderer.cpython-312-x86_64-linux-gnu.so",
                     "pybullet-3.2.7.dist-info/METADATA", "pybullet-3.2.7.dist-info/RECORD"}
    assert "pybullet.cpython-312-x86_64-linux-gnu.so,sha256=" in record
    assert "pybullet_data" not in record


def test_parameters_come_from_the_environment(monkeypatch) -> None:
    monkeypatch.setenv("TRAIN_BUDGET", "90")
    monkeypatch.setenv("LOOP_MODES", "inline")
    p = gpu_job.params(dry=False)
    assert p["TRAIN_BUDGET"] == 90 and p["LOOP_MODES"] == "inline" and p["GPU_DEVICE"] == "cuda"
    assert gpu_job.params(dry=True)["GPU_DEVICE"] == "cpu"
    assert gpu_job._loop_modes("inline, overlapped,overlapped-cpu", "cuda") == [
        ("inline", False, "cuda"), ("overlapped", True, "cuda"), ("overlapped-cpu", True, "cpu")]


def test_cuda_is_refused_where_torch_sees_no_gpu() -> None:
    if torch.cuda.is_available():
        assert check_device("cuda") == "cuda"
        return
    with pytest.raises(InputError, match="'cuda' needs a GPU"):
        check_device("cuda", "detector.device")
    with pytest.raises(InputError, match="not one of cpu, cuda"):
        check_device("tpu")
