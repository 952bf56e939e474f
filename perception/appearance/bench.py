"""``perception bench encoder``: milliseconds per frame of the appearance encoder, torch
against onnxruntime, as the closed loop calls it.

One 640 × 480 frame, ``--crops`` boxes (default 3) of the sizes the simulator's camera sees
(24, 44 and 90 px tall persons in turn: a quarter of the labelled boxes are under 24 px,
half under 44), one call per frame (cut, resize, normalise, network, in one batch), the
shipped weights, one thread each (torch's process-wide, onnxruntime's intra-op). The two
runtimes are timed in alternation, call by call (which one goes first swaps each round),
so that a load change on the host falls on both; the figure is the median over
``rounds × repeats`` calls each. ``split_ms`` breaks torch's call into the crop cut and
resize, the preprocessing and the network (medians over the same number of calls).

JSON: ``ms_per_frame`` {``torch``, ``onnxruntime``} of the shipped encoder or
``--weights`` (ms; onnxruntime null where it is not installed, with a ``note``),
``ratio`` (torch / onnxruntime), ``crops``, ``threads``, ``rounds``, ``repeats``,
``goal_le_2ms`` (the faster runtime at or under
``GOAL_MS_PER_FRAME``), ``split_ms``, ``cosine_min`` (the two runtimes' least cosine
similarity on the frame's crops), ``host`` (CPU count and model).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
from collections.abc import Callable

import numpy as np

from perception.errors import InputError
from perception.fileio import write_text_atomic
from perception.timing import alternating, warm_up

GOAL_MS_PER_FRAME = 2.0
HEIGHTS_PX = (24.0, 44.0, 90.0)
ASPECT = 0.4  # person width / height
DEFAULT_CROPS, DEFAULT_ROUNDS, DEFAULT_REPEATS = 3, 5, 40
WARMUP = 5


def bench_frame(crops: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A smooth random ``(480, 640, 3)`` uint8 frame and ``(crops, 4)`` boxes x1, y1, x2,
    y2 px of persons ``HEIGHTS_PX`` tall in turn, spread over the frame."""
    import cv2

    rng = np.random.default_rng(seed)
    frame = cv2.GaussianBlur(rng.integers(0, 256, (480, 640, 3), dtype=np.uint8), (7, 7), 3)
    boxes = []
    for k in range(crops):
        h = HEIGHTS_PX[k % len(HEIGHTS_PX)]
        x = 20.0 + (k * 97.3) % 560.0
        y = 140.0 + (k * 53.1) % 200.0
        boxes.append([x, y, x + ASPECT * h, y + h])
    return frame, np.array(boxes, dtype=np.float64).reshape(-1, 4)


def _cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` where there is one), else the machine."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def measure(crops: int = DEFAULT_CROPS, rounds: int = DEFAULT_ROUNDS,
            repeats: int = DEFAULT_REPEATS, threads: int = 1,
            weights: str | os.PathLike | None = None) -> dict:
    """The benchmark's JSON object (see the module docstring); ``weights`` None = the
    shipped encoder."""
    import torch

    from perception.build import build_encoder

    for name, value in (("--crops", crops), ("--rounds", rounds), ("--repeats", repeats),
                        ("threads", threads)):
        if int(value) < 1:
            raise InputError(f"perception bench encoder: {name} must be 1 or more, got {value}.")
    cfg = {"kind": "cnn", "weights": None if weights is None else str(weights),
           "threads": threads, "runtime": "torch", "options": {}}
    torch_enc, _ = build_encoder(cfg)
    runtimes: dict[str, Callable] = {"torch": torch_enc}
    note = None
    try:
        runtimes["onnxruntime"], _ = build_encoder({**cfg, "runtime": "onnxruntime"})
    except InputError as err:
        if "not installed" not in str(err):
            raise
        note = str(err)
    frame, boxes = bench_frame(crops)
    times: dict[str, list[float]] = {k: [] for k in runtimes}
    calls = {name: (lambda enc=enc: enc(frame, boxes)) for name, enc in runtimes.items()}
    warm_up(list(calls.values()), WARMUP)
    for r in range(rounds):  # each round in the other order, so neither always goes first
        order = list(calls) if r % 2 == 0 else list(calls)[::-1]
        for name, samples in zip(order, alternating([calls[n] for n in order], repeats),
                                 strict=True):
            times[name] += samples
    ms = {k: round(statistics.median(v), 3) for k, v in times.items()}
    crops_arr = torch_enc.resize_crops(frame, boxes)
    x = torch_enc.preprocess(crops_arr)

    def network() -> None:
        with torch.inference_mode():
            torch_enc.net(x)

    split = {"crop_resize": lambda: torch_enc.resize_crops(frame, boxes),
             "preprocess": lambda: torch_enc.preprocess(crops_arr), "network": network}
    split_ms = {k: round(statistics.median(alternating([f], rounds * repeats)[0]), 3)
                for k, f in split.items()}
    out = {
        "ms_per_frame": {"torch": ms["torch"], "onnxruntime": ms.get("onnxruntime")},
        "ratio": round(ms["torch"] / ms["onnxruntime"], 3) if "onnxruntime" in ms else None,
        "crops": int(crops), "threads": int(threads), "rounds": int(rounds),
        "repeats": int(repeats), "goal_ms_per_frame": GOAL_MS_PER_FRAME,
        "goal_le_2ms": bool(min(ms.values()) <= GOAL_MS_PER_FRAME),
        "split_ms": {"torch": split_ms},
        "cosine_min": None,
        "host": {"cpus": os.cpu_count(), "processor": _cpu_model()},
    }
    if "onnxruntime" in runtimes:
        a, b = torch_enc(frame, boxes), runtimes["onnxruntime"](frame, boxes)
        out["cosine_min"] = round(float(np.min(np.sum(a * b, axis=1))), 7)
    if note:
        out["note"] = note
    return out


def main(args: argparse.Namespace) -> int:
    """``perception bench encoder [--crops N] [--rounds R] [--repeats K] [--weights FILE]
    [--json OUT]``."""
    result = measure(crops=DEFAULT_CROPS if args.crops is None else args.crops,
                     rounds=DEFAULT_ROUNDS if args.rounds is None else args.rounds,
                     repeats=DEFAULT_REPEATS if args.repeats is None else args.repeats,
                     weights=getattr(args, "weights", None))
    text = json.dumps(result, indent=2)
    print(text)
    if args.json_out:
        write_text_atomic(args.json_out, text + "\n")
    sys.stdout.flush()
    return 0
