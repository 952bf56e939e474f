"""``bench/gpu.sh --dry-run``: every stage of the GPU job on the CPU with tiny data, so
that the script is known to work before a lent machine's minutes are spent on it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))

import pack_weights  # noqa: E402
from gpu_job import MAX_FILES  # noqa: E402

from perception.detector import Detector  # noqa: E402


@pytest.mark.slow
def test_dry_run_brings_back_every_file(tmp_path) -> None:
    out = tmp_path / "out"
    env = {**os.environ, "OUT": str(out), "GPU_WORK": str(tmp_path / "work"),
           "PY": sys.executable}
    res = subprocess.run(["bash", str(ROOT / "bench" / "gpu.sh"), "--dry-run"], env=env,
                         capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-2000:]
    names = sorted(p.name for p in out.iterdir())
    assert len(names) <= MAX_FILES and all(p.is_file() for p in out.iterdir())
    assert {"probe.json", "summary.json", "log.txt", "evaluate.json"} <= set(names)

    probe = json.loads((out / "probe.json").read_text())
    assert probe["status"] == "ok" and probe["cuda"]["available"] in (True, False)
    assert probe["egl"]["mode"] in ("gpu", "software", "tiny")

    summary = json.loads((out / "summary.json").read_text())
    assert summary["dry_run"] is True
    assert {s: v["status"] for s, v in summary["stages"].items()} == dict.fromkeys(
        ("probe", "loop", "dataset", "train", "evaluate"), "ok")
    assert set(summary["card"]) >= {"cuda", "egl", "nvidia_smi", "cpus", "torch"}
    modes = summary["loop"]["modes"]
    assert set(modes) == {"inline", "overlapped"}
    for timing in modes.values():
        assert {"render_fps", "detect_ms", "encode_ms", "track_ms", "e2e_fps"} <= set(timing)
        assert timing["device"] == "cpu" and timing["e2e_fps"] > 0
    assert summary["dataset"]["heldout"]["seed"] == 5001
    assert summary["dataset"]["train"]["images"] >= 1
    train = summary["train"]
    assert train["steps"] == 2 and train["recipe"] == "sim" and train["device"] == "cpu"
    assert {"loss", "images_per_s", "epochs", "history"} <= set(train)
    figures = summary["evaluate"]
    assert len(figures) == 3  # trained, its int8 copy, the shipped lite model
    assert all({"AP50", "mIoU", "mIoU_matched"} <= set(f) for f in figures)

    # the weights that came back (int8 parts in the dry run) load as a detector
    back = summary["weights_back"]
    assert back["int8"] is True and set(back["files"]) <= set(names)
    weights = pack_weights.unpack([out / f for f in back["files"]], tmp_path / "back.pt")
    det = Detector.from_weights(weights, config="yolov3-paddy-lite")
    assert det.detect(__import__("numpy").zeros((96, 128, 3), "uint8")).shape[1] == 6
    assert "gpu.sh: job exit 0" in (out / "log.txt").read_text()
