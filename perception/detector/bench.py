"""``perception bench detector``: size, cost and speed of every named config, as JSON.

Per config: ``params`` (trainable tensors' elements), ``residual_blocks``, ``grids`` (output
grid sides), ``gflops`` (2 × conv multiply-accumulates / 1e9 for one frame) and
``ms_per_frame`` — the median wall time of the network plus box decoding on one
``size × size`` frame, BatchNorm fused and channels-last as :class:`Detector` runs it, with
torch's threads set explicitly. The improved and standard models of equal width are timed
in alternation so that drift in machine load hits both alike; ``ratio_improved_over_standard``
is standard ms / improved ms (> 1: the paper's model is faster).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
import torch

from perception.detector.configs import CONFIGS
from perception.detector.decode import decode
from perception.detector.detector import Detector
from perception.detector.flops import gflops
from perception.detector.model import YOLOv3, build_model
from perception.fileio import write_text_atomic

PAIRS = {"full": ("yolov3-paddy", "yolov3"), "lite": ("yolov3-paddy-lite", "yolov3-lite")}
DEFAULT_REPEATS = {"full": 7, "lite": 40}
THREADS = 2
WARMUP = 3


def _runner(model: YOLOv3, size: int):
    """A zero-argument callable doing one frame's forward + decode, as Detector does."""
    fused = model.eval().fuse().to(memory_format=torch.channels_last)
    x = torch.rand(1, 3, size, size).contiguous(memory_format=torch.channels_last)
    anchors = fused.anchors_for(size)

    def run() -> None:
        with torch.inference_mode():
            decode(fused(x), anchors, fused.strides, fused.num_classes)

    return run


def _time_pair(runs: list, repeats: int) -> list[float]:
    """Median ms of each callable, timed in alternation after a warm-up."""
    for run in runs:
        for _ in range(WARMUP):
            run()
    samples: list[list[float]] = [[] for _ in runs]
    for _ in range(repeats):
        for i, run in enumerate(runs):
            t0 = time.perf_counter()
            run()
            samples[i].append((time.perf_counter() - t0) * 1000.0)
    return [statistics.median(s) for s in samples]


def benchmark(size: int = 416, repeats: int | None = None, threads: int = THREADS) -> dict:
    """Measure every config; returns the JSON-ready dict."""
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    configs: dict[str, dict] = {}
    for name in CONFIGS:
        model = build_model(name, input_size=size)
        configs[name] = {
            "head": model.config.head, "width": model.config.width, "depth": model.config.depth,
            "params": int(sum(p.numel() for p in model.parameters())),
            "residual_blocks": model.residual_blocks(), "grids": model.grids(size),
            "gflops": round(gflops(model, size), 3),
        }
    ratios = {}
    for width, (improved, standard) in PAIRS.items():
        n = repeats or DEFAULT_REPEATS[width]
        ms = _time_pair([_runner(build_model(c, input_size=size), size) for c in (improved, standard)], n)
        for c, m in zip((improved, standard), ms, strict=True):
            configs[c]["ms_per_frame"] = round(m, 2)
            configs[c]["fps"] = round(1000.0 / m, 1)
        ratios[width] = round(ms[1] / ms[0], 3)
    # end to end (letterbox a 640×480 frame, network, decode, threshold, NMS) for the default
    det = Detector(build_model("yolov3-paddy-lite", input_size=size))
    frame = np.random.default_rng(0).integers(0, 255, (480, 640, 3), dtype=np.uint8)
    e2e = _time_pair([lambda: det.detect(frame)], repeats or DEFAULT_REPEATS["lite"])[0]
    lite_ms = configs["yolov3-paddy-lite"]["ms_per_frame"]
    return {
        "size": size, "threads": threads, "device": "cpu",
        "timing": "median ms of network + decode, batch 1, BN fused, channels-last, inference_mode",
        "configs": configs,
        "ratio_improved_over_standard": ratios,
        "e2e_ms_per_frame_640x480": {"yolov3-paddy-lite": round(e2e, 2)},
        "goals": {"ratio_full_ge_1.30": ratios["full"] >= 1.30, "ratio_lite_ge_1.30": ratios["lite"] >= 1.30,
                  "lite_fps_ge_30": lite_ms <= 1000.0 / 30.0},
    }


def main(args: argparse.Namespace) -> int:
    """Entry point of ``perception bench detector`` (args: ``size``, ``json_out``, ``repeats``)."""
    size = int(getattr(args, "size", 416) or 416)
    if size % 32:
        from perception.errors import InputError

        raise InputError(f"--size {size}: the detector input must be a multiple of 32.")
    result = benchmark(size, getattr(args, "repeats", None))
    text = json.dumps(result, indent=2)
    print(text)
    out = getattr(args, "json_out", None)
    if out:
        write_text_atomic(out, text + "\n")
    return 0
