"""``perception bench detector``: size, cost and speed of every named config, as JSON.

Per config: ``params`` (trainable tensors' elements), ``residual_blocks``, ``grids`` (output
grid sides), ``gflops`` (2 × conv multiply-accumulates / 1e9 for one frame) and
``ms_per_frame`` — the median wall time of the network plus box decoding on one input of
``size`` (``416``: square; ``512x384``: 4:3), BatchNorm fused and channels-last as :class:`Detector` runs it, with
torch's threads set explicitly. The improved and standard models of equal width are timed
in alternation so that drift in machine load hits both alike; ``ratio_improved_over_standard``
is standard ms / improved ms (> 1: the paper's model is faster). ``ratio_rounds`` gives the
quartiles of the per-round ratios (one round = one improved and one standard frame back to
back), so that a reader sees how much of a difference is noise, and
``gflops_ratio_improved_over_standard`` is the ceiling that convolution work sets: both
models share the backbone, so the ratio of wall times lands near the ratio of FLOPs.
Where the CPU has native bfloat16 (AMX / AVX512-BF16), ``bf16`` repeats the timing with the
network in bfloat16, as ``Detector(precision="bf16")`` runs it.
``ratio_wide_over_lite`` times ``yolov3-paddy-lite-wide`` in alternation with the lite
model (network quartiles per round, and end to end on a 640×480 frame): the capacity
lever's price. ``runtimes`` times the lite model end to end under torch and under
onnxruntime (``detector.runtime``), in alternation; ``null`` where onnx / onnxruntime are
not installed.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
import torch

from perception.detector.configs import CONFIGS
from perception.detector.detector import Detector, bf16_supported
from perception.detector.flops import gflops
from perception.detector.input_size import as_wh, parse_input_size, size_text
from perception.detector.model import YOLOv3, build_model
from perception.fileio import write_text_atomic

PAIRS = {"full": ("yolov3-paddy", "yolov3"), "lite": ("yolov3-paddy-lite", "yolov3-lite")}
#: The capacity lever, timed in alternation with the lite model it widens.
WIDE_PAIR = ("yolov3-paddy-lite-wide", "yolov3-paddy-lite")
DEFAULT_REPEATS = {"full": 15, "lite": 40}
THREADS = 2
WARMUP = 3


def _model(name: str, size: tuple[int, int]) -> YOLOv3:
    return build_model(name, input_size=size[0], input_height=size[1])


def _runner(model: YOLOv3, size: tuple[int, int], bf16: bool = False):
    """A zero-argument callable doing one frame's network + decode through :meth:`Detector.raw`."""
    det = Detector(model, input_size=size[0], input_height=size[1],
                   precision="bf16" if bf16 else "fp32")
    x = torch.rand(1, 3, size[1], size[0]).contiguous(memory_format=torch.channels_last)
    return lambda: det.raw(x)


def _time_rounds(runs: list, repeats: int) -> list[list[float]]:
    """ms samples of each callable, timed in alternation (one round = each once) after a warm-up."""
    for run in runs:
        for _ in range(WARMUP):
            run()
    samples: list[list[float]] = [[] for _ in runs]
    for _ in range(repeats):
        for i, run in enumerate(runs):
            t0 = time.perf_counter()
            run()
            samples[i].append((time.perf_counter() - t0) * 1000.0)
    return samples


def _time_pair(runs: list, repeats: int) -> list[float]:
    """Median ms of each callable, timed in alternation after a warm-up."""
    return [statistics.median(s) for s in _time_rounds(runs, repeats)]


def _quartiles(values: list[float]) -> dict[str, float]:
    """25th, 50th and 75th percentiles, rounded to 3 decimals."""
    q = np.percentile(np.asarray(values), [25, 50, 75])
    return {"p25": round(float(q[0]), 3), "median": round(float(q[1]), 3),
            "p75": round(float(q[2]), 3), "rounds": len(values)}


def _time_widths(size: tuple[int, int], repeats: int | None, bf16: bool
                 ) -> tuple[dict, dict, dict]:
    """ms per config, ratio of medians and per-round ratio quartiles for both widths."""
    ms_by_config: dict[str, float] = {}
    ratios, rounds = {}, {}
    for width, (improved, standard) in PAIRS.items():
        n = repeats or DEFAULT_REPEATS[width]
        runs = [_runner(_model(c, size), size, bf16) for c in (improved, standard)]
        imp, std = _time_rounds(runs, n)
        ms_by_config[improved], ms_by_config[standard] = statistics.median(imp), statistics.median(std)
        ratios[width] = round(ms_by_config[standard] / ms_by_config[improved], 3)
        rounds[width] = _quartiles([s / i for i, s in zip(imp, std, strict=True)])
    return ms_by_config, ratios, rounds


def _time_runtimes(size: tuple[int, int], frame: np.ndarray, repeats: int,
                   threads: int) -> dict | None:
    """End-to-end ms of the lite model under torch and onnxruntime, in alternation."""
    try:
        import onnx  # noqa: F401
        import onnxruntime  # noqa: F401
    except ImportError:
        return None
    import tempfile
    from pathlib import Path

    from perception.detector.export import export_onnx
    from perception.detector.onnx_detector import OnnxDetector
    from perception.detector.weights import save_weights

    model = _model("yolov3-paddy-lite", size)
    with tempfile.TemporaryDirectory(prefix="bench-onnx-") as tmp:
        save_weights(model, Path(tmp) / "lite.pt", ["person", "water_buffalo"])
        ort = OnnxDetector(export_onnx(Path(tmp) / "lite.pt", Path(tmp) / "lite.onnx"),
                           threads=threads)
    det = Detector(model)
    torch_ms, ort_ms = _time_pair([lambda: det.detect(frame), lambda: ort.detect(frame)], repeats)
    return {"e2e_ms_per_frame_640x480": {"torch": round(torch_ms, 2),
                                         "onnxruntime": round(ort_ms, 2)},
            "ratio_torch_over_onnxruntime": round(torch_ms / ort_ms, 3)}


def benchmark(size: int | tuple[int, int] = 416, repeats: int | None = None,
              threads: int = THREADS) -> dict:
    """Measure every config at ``size`` (a square's side or ``(W, H)``); returns the
    JSON-ready dict."""
    size = as_wh(size)
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    configs: dict[str, dict] = {}
    for name in CONFIGS:
        model = _model(name, size)
        configs[name] = {
            "head": model.config.head, "width": model.config.width, "depth": model.config.depth,
            "params": int(sum(p.numel() for p in model.parameters())),
            "residual_blocks": model.residual_blocks(),
            # output grid sides; [rows, columns] per scale for a rectangular input
            "grids": (model.grids(size[0]) if size[0] == size[1]
                      else [[size[1] // s, size[0] // s] for s in model.strides]),
            "gflops": round(gflops(model, size), 3),
        }
    ms_by_config, ratios, rounds = _time_widths(size, repeats, bf16=False)
    for c, m in ms_by_config.items():
        configs[c]["ms_per_frame"] = round(m, 2)
        configs[c]["fps"] = round(1000.0 / m, 1)
    wide_ms, lite_alt_ms = _time_rounds([_runner(_model(c, size), size) for c in WIDE_PAIR],
                                        repeats or DEFAULT_REPEATS["lite"])
    configs[WIDE_PAIR[0]]["ms_per_frame"] = round(statistics.median(wide_ms), 2)
    configs[WIDE_PAIR[0]]["fps"] = round(1000.0 / statistics.median(wide_ms), 1)
    wide_rounds = _quartiles([w / n for w, n in zip(wide_ms, lite_alt_ms, strict=True)])
    flop_ratios = {w: round(configs[s]["gflops"] / configs[i]["gflops"], 3) for w, (i, s) in PAIRS.items()}
    bf16 = None
    if bf16_supported():
        bf16_ms, bf16_ratios, bf16_rounds = _time_widths(size, repeats, bf16=True)
        bf16 = {"ms_per_frame": {c: round(m, 2) for c, m in bf16_ms.items()},
                "ratio_improved_over_standard": bf16_ratios, "ratio_rounds": bf16_rounds}
    # end to end (letterbox a 640×480 frame, network, decode, threshold, NMS) for the default
    det = Detector(_model("yolov3-paddy-lite", size))
    frame = np.random.default_rng(0).integers(0, 255, (480, 640, 3), dtype=np.uint8)
    det_wide = Detector(_model(WIDE_PAIR[0], size))
    e2e, e2e_wide = _time_pair([lambda: det.detect(frame), lambda: det_wide.detect(frame)],
                               repeats or DEFAULT_REPEATS["lite"])
    if bf16 is not None:
        det16 = Detector(_model("yolov3-paddy-lite", size), precision="bf16")
        bf16["e2e_ms_per_frame_640x480"] = {"yolov3-paddy-lite": round(
            _time_pair([lambda: det16.detect(frame)], repeats or DEFAULT_REPEATS["lite"])[0], 2)}
    runtimes = _time_runtimes(size, frame, repeats or DEFAULT_REPEATS["lite"], threads)
    lite_ms = configs["yolov3-paddy-lite"]["ms_per_frame"]
    return {
        "size": size_text(*size), "threads": threads, "device": "cpu",
        "timing": "median ms of network + decode, batch 1, BN fused, channels-last, inference_mode",
        "configs": configs,
        "ratio_improved_over_standard": ratios,
        "ratio_rounds": rounds,
        "gflops_ratio_improved_over_standard": flop_ratios,
        "bf16": bf16,
        "e2e_ms_per_frame_640x480": {"yolov3-paddy-lite": round(e2e, 2),
                                     WIDE_PAIR[0]: round(e2e_wide, 2)},
        # wide ms / lite ms per round (> 1: the wide model is slower), and the end-to-end ratio
        "ratio_wide_over_lite": {"network": wide_rounds,
                                 "e2e": round(e2e_wide / e2e, 3)},
        "runtimes": runtimes,
        "goals": {"ratio_full_ge_1.30": ratios["full"] >= 1.30, "ratio_lite_ge_1.30": ratios["lite"] >= 1.30,
                  "lite_fps_ge_30": lite_ms <= 1000.0 / 30.0,
                  "lite_e2e_le_25ms": e2e <= 25.0, "wide_e2e_le_25ms": e2e_wide <= 25.0,
                  "lite_onnxruntime_e2e_le_25ms": (None if runtimes is None else
                      runtimes["e2e_ms_per_frame_640x480"]["onnxruntime"] <= 25.0)},
    }


def main(args: argparse.Namespace) -> int:
    """Entry point of ``perception bench detector`` (args: ``size``, ``json_out``, ``repeats``)."""
    size = parse_input_size(getattr(args, "size", 416) or 416, "--size")
    result = benchmark(size, getattr(args, "repeats", None))
    text = json.dumps(result, indent=2)
    print(text)
    out = getattr(args, "json_out", None)
    if out:
        write_text_atomic(out, text + "\n")
    return 0
