"""``perception bench train``: where a training step's time goes, as JSON.

On a small synthetic dataset written to a temporary folder (640×480 JPEGs of random
texture with 1–5 labelled boxes each, so that decoding and augmenting cost what real
images do):

* ``data_ms_per_image`` — median ms to load, letterbox and augment one item, for the
  paper's flips (``paper``) and the ``sim`` recipe's mosaic / affine / HSV (``sim``);
* ``step_ms`` — median ms of one optimiser step (forward, the sim loss, backward, Adam) on
  a batch already in memory, per precision (``fp32``, and ``bf16`` autocast where the CPU
  runs bfloat16 natively), contiguous and channels-last;
* ``images_per_s`` — batch / (step + batch × sim data time), per precision: what one
  process training serially (``--workers 0``) can reach.

``--config`` picks the network (default ``yolov3-paddy-lite``), ``--size`` the input.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import torch

from perception.detector.configs import DEFAULT_CONFIG, get_config
from perception.detector.datasets import read_dataset
from perception.detector.detector import bf16_supported
from perception.detector.input_size import as_wh, parse_input_size, size_text
from perception.detector.loss_sim import sim_loss
from perception.detector.model import build_model
from perception.detector.recipe import make_recipe
from perception.detector.train_data import DetectionDataset, collate
from perception.fileio import write_text_atomic

THREADS = 2
BATCH = 8


def _synthetic_dataset(root: Path, images: int, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    (root / "images").mkdir(parents=True)
    (root / "labels").mkdir()
    (root / "dataset.yaml").write_text("names: [person, water_buffalo]\n")
    for i in range(images):
        small = rng.integers(0, 255, (60, 80, 3), dtype=np.uint8)
        img = cv2.resize(small, (640, 480), interpolation=cv2.INTER_CUBIC)
        cv2.imwrite(str(root / "images" / f"{i:04d}.jpg"), img, [cv2.IMWRITE_JPEG_QUALITY, 85])
        rows = []
        for _ in range(int(rng.integers(1, 6))):
            w, h = rng.uniform(0.02, 0.3, 2)
            cx, cy = rng.uniform(w / 2, 1 - w / 2), rng.uniform(h / 2, 1 - h / 2)
            rows.append(f"{int(rng.integers(0, 2))} {cx:.6f} {cy:.6f} {w:.6f} {h:.6f}")
        (root / "labels" / f"{i:04d}.txt").write_text("\n".join(rows) + "\n")


def _data_ms(ds: DetectionDataset, repeats: int) -> float:
    times = []
    for i in range(repeats):
        t0 = time.perf_counter()
        ds[i % len(ds)]
        times.append((time.perf_counter() - t0) * 1000.0)
    return statistics.median(times[2:])


def _step_ms(config: str, size: tuple[int, int], batch: tuple, bf16: bool, channels_last: bool,
             repeats: int) -> float:
    model = build_model(config, input_size=size[0], input_height=size[1]).train()
    if channels_last:
        model = model.to(memory_format=torch.channels_last)
    opt = torch.optim.Adam(model.parameters(), lr=1e-4)
    images, targets = batch
    if channels_last:
        images = images.contiguous(memory_format=torch.channels_last)
    times = []
    for _ in range(repeats + 2):
        t0 = time.perf_counter()
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            maps = model(images)
        loss, _ = sim_loss([m.float() for m in maps], targets, model.anchors,
                           model.strides, model.num_classes, 2.0)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        times.append((time.perf_counter() - t0) * 1000.0)
    return statistics.median(times[2:])


def benchmark(config: str = DEFAULT_CONFIG, size: int | tuple[int, int] = 416,
              repeats: int | None = None, threads: int = THREADS) -> dict:
    get_config(config)
    size = as_wh(size)
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    n = repeats or 8
    with tempfile.TemporaryDirectory(prefix="bench-train-") as tmp:
        _synthetic_dataset(Path(tmp), 24)
        spec = read_dataset(tmp)
        data = {}
        for name in ("paper", "sim"):
            ds = DetectionDataset(list(spec.samples), spec.names, size, augment=True,
                                  aug=make_recipe(name).augment)
            data[name] = round(_data_ms(ds, 4 * n), 2)
        plain = DetectionDataset(list(spec.samples), spec.names, size)
        batch = collate([plain[i] for i in range(BATCH)])
    step: dict[str, float] = {}
    precisions = ["fp32"] + (["bf16"] if bf16_supported() else [])
    for p in precisions:
        step[p] = round(_step_ms(config, size, batch, p == "bf16", False, n), 1)
        step[f"{p}_channels_last"] = round(_step_ms(config, size, batch, p == "bf16", True, n), 1)
    ips = {p: round(BATCH / ((min(step[p], step[f"{p}_channels_last"]) + BATCH * data["sim"])
                             / 1000.0), 1) for p in precisions}
    return {"config": config, "size": size_text(*size), "threads": threads, "batch": BATCH,
            "timing": "medians; data on synthetic 640x480 JPEGs; step = forward + sim loss + "
                      "backward + Adam on an in-memory batch",
            "images_per_s": ips, "data_ms_per_image": data, "step_ms": step,
            "step_ms_per_image": {p: round(v / BATCH, 2) for p, v in step.items()}}


def main(args: argparse.Namespace) -> int:
    """Entry point of ``perception bench train`` (args: ``size``, ``config``, ``json_out``)."""
    size = parse_input_size(getattr(args, "size", 416) or 416, "--size")
    result = benchmark(getattr(args, "config", None) or DEFAULT_CONFIG, size,
                       getattr(args, "repeats", None))
    text = json.dumps(result, indent=2)
    print(text)
    if getattr(args, "json_out", None):
        write_text_atomic(args.json_out, text + "\n")
    return 0
