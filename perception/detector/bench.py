"""``perception bench detector``: size, cost and speed of every named config, as JSON.

Per config: ``params`` (trainable tensors' elements), ``residual_blocks``, ``grids`` (output
grid sides), ``gflops`` (2 × conv multiply-accumulates / 1e9 for one frame) and
``ms_per_frame`` — the median wall time of the network plus box decoding on one input of
``size`` (``416``: square; ``512x384``: 4:3), BatchNorm fused and channels-last as
:class:`Detector` runs it, with torch's threads set explicitly.

What is timed, so that the improved/standard ratio is the architecture's:

* **weights**: a pair (improved, standard) is timed with the shipped trained weights
  (``assets/models/NAME.pt``, see :mod:`perception.assets`) when both of its configs have
  them, otherwise with random weights (``weights`` says which per pair);
* **denormals**: every headline figure is timed with ``torch.set_flush_denormal(True)``.
  Randomly initialised narrow networks produce denormal floats, which the FPU handles
  tens of times slower (the lite network once took 43 ms instead of 16); trained weights
  do not. ``denormals`` repeats the pairs with random and (where shipped) trained weights,
  flushed and unflushed, so that the trap is visible beside the honest figure;
* **rounds**: the configs are timed in alternation (one improved frame, one standard
  frame, ``repeats`` times per round, both widths in each round) over ``rounds`` rounds,
  so that drift in machine load hits both alike. ``ratio_improved_over_standard`` is the
  median over rounds of each round's standard ms / improved ms (medians within the round;
  > 1: the paper's model is faster) and ``ratio_spread`` its ``median``, ``min`` and
  ``max`` over rounds; ``ratio_rounds`` keeps the quartiles of the per-frame ratios.

``gflops_ratio_improved_over_standard`` is the ceiling that convolution work sets: both
models share the backbone, so the ratio of wall times lands near the ratio of FLOPs.
Where the CPU has native bfloat16 (AMX / AVX512-BF16), ``bf16`` repeats the timing with the
network in bfloat16, as ``Detector(precision="bf16")`` runs it.
``ratio_wide_over_lite`` times ``yolov3-paddy-lite-wide`` in alternation with the lite
model (network quartiles per frame pair, and end to end on a 640×480 frame): the capacity
lever's price. ``runtimes`` times the lite model end to end under torch and under
onnxruntime (``detector.runtime``), in alternation; ``null`` where onnx / onnxruntime are
not installed. ``quick`` (``--quick``) times fewer frames per round and skips ``bf16``: a
smoke run, not figures.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import statistics
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import torch

from perception import assets
from perception.detector.configs import CONFIGS
from perception.detector.detector import Detector, bf16_supported
from perception.detector.flops import gflops
from perception.detector.input_size import as_wh, parse_input_size, size_text
from perception.detector.model import YOLOv3, build_model
from perception.detector.weights import load_weights
from perception.errors import InputError
from perception.fileio import write_text_atomic
from perception.timing import alternating, warm_up

PAIRS = {"full": ("yolov3-paddy", "yolov3"), "lite": ("yolov3-paddy-lite", "yolov3-lite")}
#: The capacity lever, timed in alternation with the lite model it widens.
WIDE_PAIR = ("yolov3-paddy-lite-wide", "yolov3-paddy-lite")
#: frames per config per round (``--repeats`` overrides both), and with ``--quick``
DEFAULT_REPEATS = {"full": 4, "lite": 10}
QUICK_REPEATS = {"full": 1, "lite": 3}
DEFAULT_ROUNDS = 5
THREADS = 2
WARMUP = 3
#: a round's ratio may sit this far from the median of rounds (the issue's ±0.02)
SPREAD_GOAL = 0.02

Run = Callable[[], object]


@contextlib.contextmanager
def denormals_flushed(flush: bool) -> Iterator[bool]:
    """``torch.set_flush_denormal(flush)`` for the block (then off, torch's default);
    yields whether the CPU honoured it (False: no SSE3 / no flush-to-zero support)."""
    honoured = bool(torch.set_flush_denormal(flush))
    try:
        yield honoured
    finally:
        torch.set_flush_denormal(False)


def trained_weights(name: str) -> Path | None:
    """The shipped trained weights of config ``name`` (``assets/models/NAME.pt``), or None."""
    path = Path(assets.MODELS_DIR) / f"{name}.pt"
    return path if path.is_file() else None


def _model(name: str, size: tuple[int, int], kind: str = "random") -> YOLOv3:
    """Config ``name``'s network: the shipped weights (``kind="trained"``) or a random
    initialisation seeded by the name, so that every run times the same numbers."""
    if kind == "trained":
        path = trained_weights(name)
        if path is None:
            raise InputError(f"{assets.MODELS_DIR}: no trained weights {name}.pt there")
        return load_weights(path, expected_config=name)[0]
    torch.manual_seed(sum(name.encode()))
    return build_model(name, input_size=size[0], input_height=size[1])


def _pair_kind(width: str) -> str:
    """``trained`` when both configs of the pair ship trained weights, else ``random``."""
    return "trained" if all(trained_weights(c) for c in PAIRS[width]) else "random"


def _runner(model: YOLOv3, size: tuple[int, int], bf16: bool = False) -> Run:
    """A zero-argument callable doing one frame's network + decode through :meth:`Detector.raw`."""
    det = Detector(model, input_size=size[0], input_height=size[1],
                   precision="bf16" if bf16 else "fp32")
    x = torch.rand(1, 3, size[1], size[0], generator=torch.Generator().manual_seed(0))
    x = x.contiguous(memory_format=torch.channels_last)
    return lambda: det.raw(x)


def _warm(runs: list[Run]) -> None:
    warm_up(runs, WARMUP)


def _time_rounds(runs: list[Run], repeats: int, warm: bool = True) -> list[list[float]]:
    """ms samples of each callable, timed in alternation (each once, ``repeats`` times)
    after a warm-up (unless ``warm`` is False: they are warm already)."""
    if warm:
        _warm(runs)
    return alternating(runs, repeats)


def _time_pair(runs: list[Run], repeats: int) -> list[float]:
    """Median ms of each callable, timed in alternation after a warm-up."""
    return [statistics.median(s) for s in _time_rounds(runs, repeats)]


def _quartiles(values: list[float]) -> dict[str, float]:
    """25th, 50th and 75th percentiles, rounded to 3 decimals."""
    q = np.percentile(np.asarray(values), [25, 50, 75])
    return {"p25": round(float(q[0]), 3), "median": round(float(q[1]), 3),
            "p75": round(float(q[2]), 3), "rounds": len(values)}


def spread(values: list[float]) -> dict:
    """``median``, ``min`` and ``max`` of per-round ratios (3 decimals), and the ratios."""
    return {"median": round(statistics.median(values), 3), "min": round(min(values), 3),
            "max": round(max(values), 3), "rounds": [round(v, 3) for v in values]}


def time_pairs(pairs: dict[str, tuple[Run, Run]], rounds: int, repeats: dict[str, int]
               ) -> dict[str, dict]:
    """Time each width's (improved, standard) callables in alternation, all widths in
    every round. Per width: ``improved_ms`` and ``standard_ms`` (medians of all frames),
    ``ratio`` (median over rounds of standard / improved medians), ``spread`` and
    ``per_frame`` (quartiles of frame-pair ratios)."""
    for runs in pairs.values():
        _warm(list(runs))
    imp: dict[str, list[list[float]]] = {w: [] for w in pairs}
    std: dict[str, list[list[float]]] = {w: [] for w in pairs}
    for _ in range(rounds):
        for width, runs in pairs.items():
            a, b = _time_rounds(list(runs), repeats[width], warm=False)
            imp[width].append(a)
            std[width].append(b)
    out = {}
    for width in pairs:
        per_round = [statistics.median(s) / statistics.median(i)
                     for i, s in zip(imp[width], std[width], strict=True)]
        flat_i = [v for r in imp[width] for v in r]
        flat_s = [v for r in std[width] for v in r]
        out[width] = {"improved_ms": statistics.median(flat_i),
                      "standard_ms": statistics.median(flat_s),
                      "ratio": round(statistics.median(per_round), 3),
                      "spread": spread(per_round),
                      "per_frame": _quartiles([s / i for i, s in zip(flat_i, flat_s, strict=True)])}
    return out


def _pair_runs(widths: list[str], kind: str | dict[str, str], size: tuple[int, int],
               bf16: bool = False) -> dict[str, tuple[Run, Run]]:
    kinds = kind if isinstance(kind, dict) else dict.fromkeys(widths, kind)
    return {w: (_runner(_model(PAIRS[w][0], size, kinds[w]), size, bf16),
                _runner(_model(PAIRS[w][1], size, kinds[w]), size, bf16)) for w in widths}


def _summary(timed: dict[str, dict]) -> dict:
    """``ms_per_frame`` per config and ``ratio_improved_over_standard`` per width."""
    ms = {}
    for width, t in timed.items():
        ms[PAIRS[width][0]] = round(t["improved_ms"], 2)
        ms[PAIRS[width][1]] = round(t["standard_ms"], 2)
    return {"ms_per_frame": ms,
            "ratio_improved_over_standard": {w: t["ratio"] for w, t in timed.items()},
            "ratio_spread": {w: t["spread"] for w, t in timed.items()}}


def _denormals(size: tuple[int, int], rounds: int, repeats: dict[str, int],
               headline: dict[str, dict], kinds: dict[str, str]) -> dict:
    """The pairs with random and (where shipped) trained weights, denormals flushed and
    not; the headline's own timings are reused where they are one of these."""
    trained = [w for w in PAIRS if kinds[w] == "trained"]
    out: dict = {"flushed": {}, "unflushed": {}}
    for flush, label in ((True, "flushed"), (False, "unflushed")):
        with denormals_flushed(flush) as honoured:
            if flush:
                out["flush_supported"] = honoured
            for kind, widths in (("random", list(PAIRS)), ("trained", trained)):
                if not widths:
                    continue
                reuse = {w: headline[w] for w in widths if flush and kinds[w] == kind}
                todo = [w for w in widths if w not in reuse]
                timed = time_pairs(_pair_runs(todo, kind, size), rounds, repeats) if todo else {}
                out[label][kind] = _summary({w: {**reuse, **timed}[w] for w in widths})
    return out


def _time_runtimes(size: tuple[int, int], frame: np.ndarray, repeats: int,
                   threads: int) -> dict | None:
    """End-to-end ms of the lite model (trained where shipped) under torch, onnxruntime
    and, where the shipped int8 model belongs to the shipped weights, onnxruntime int8
    (the stack's default precision), in alternation: at ``threads`` threads and at one
    (the overlapped loop's worker runs the detector on one core beside the renderer).
    Trained weights are timed at their own input, as the stack runs them; random ones at
    ``size``. ``size`` in the result says which."""
    try:
        import onnx  # noqa: F401
        import onnxruntime  # noqa: F401
    except ImportError:
        return None
    import tempfile

    from perception.detector.export import export_onnx
    from perception.detector.onnx_detector import OnnxDetector
    from perception.detector.quantize import check_source, int8_path
    from perception.detector.weights import save_weights

    name = "yolov3-paddy-lite"
    out: dict = {"weights": "trained" if trained_weights(name) else "random"}
    with tempfile.TemporaryDirectory(prefix="bench-onnx-") as tmp:
        source = trained_weights(name)
        if source is None:
            source = Path(tmp) / "lite.pt"
            save_weights(_model(name, size), source, ["person", "water_buffalo"])
        model = load_weights(source, expected_config=name)[0]
        if out["weights"] == "trained":
            size = (model.input_size, model.input_height)
        out["size"] = size_text(*size)
        fp32 = export_onnx(source, Path(tmp) / "lite.onnx", img_size=size)
        int8 = int8_path(source)
        if int8.is_file():
            probe = OnnxDetector(int8, threads=1)
            try:
                check_source(int8, probe.metadata, source, "bench")
                usable = (probe.input_size, probe.input_height) == tuple(size)
            except InputError:
                usable = False
            if not usable:
                int8 = None
        else:
            int8 = None
        for label, n in (("e2e_ms_per_frame_640x480", threads), ("one_thread", 1)):
            torch.set_num_threads(n)
            detectors = {"torch": Detector(model, input_size=size[0], input_height=size[1]),
                         "onnxruntime": OnnxDetector(fp32, threads=n)}
            if int8 is not None:
                detectors["onnxruntime_int8"] = OnnxDetector(int8, threads=n)
            runs = {k: (lambda d=d: d.detect(frame)) for k, d in detectors.items()}
            medians = _time_pair(list(runs.values()), repeats)
            out[label] = {k: round(v, 2) for k, v in zip(runs, medians, strict=True)}
        torch.set_num_threads(threads)
    both = out["e2e_ms_per_frame_640x480"]
    out["ratio_torch_over_onnxruntime"] = round(both["torch"] / both["onnxruntime"], 3)
    one = out["one_thread"]
    out["one_thread_ratio_torch_over_onnxruntime"] = round(one["torch"] / one["onnxruntime"], 3)
    if "onnxruntime_int8" in one:
        out["one_thread_ratio_fp32_over_int8"] = round(one["onnxruntime"] /
                                                       one["onnxruntime_int8"], 3)
    return out


def _describe(name: str, size: tuple[int, int]) -> dict:
    model = build_model(name, input_size=size[0], input_height=size[1])
    return {
        "head": model.config.head, "width": model.config.width, "depth": model.config.depth,
        "params": int(sum(p.numel() for p in model.parameters())),
        "residual_blocks": model.residual_blocks(),
        # output grid sides; [rows, columns] per scale for a rectangular input
        "grids": (model.grids(size[0]) if size[0] == size[1]
                  else [[size[1] // s, size[0] // s] for s in model.strides]),
        "gflops": round(gflops(model, size), 3),
    }


def benchmark(size: int | tuple[int, int] = 416, repeats: int | None = None,
              threads: int = THREADS, rounds: int = DEFAULT_ROUNDS,
              quick: bool = False) -> dict:
    """Measure every config at ``size`` (a square's side or ``(W, H)``) over ``rounds``
    rounds of ``repeats`` frames per config (default per width: :data:`DEFAULT_REPEATS`,
    or :data:`QUICK_REPEATS` with ``quick``); returns the JSON-ready dict."""
    if rounds < 1 or (repeats is not None and repeats < 1):
        raise InputError(f"bench detector: --rounds ({rounds}) and --repeats ({repeats}) "
                         "must be at least 1")
    size = as_wh(size)
    torch.set_num_threads(threads)
    per_round = ({w: repeats for w in PAIRS} if repeats is not None
                 else dict(QUICK_REPEATS if quick else DEFAULT_REPEATS))
    lite_n = per_round["lite"] * rounds
    configs = {name: _describe(name, size) for name in CONFIGS}
    kinds = {w: _pair_kind(w) for w in PAIRS}
    with denormals_flushed(True):
        headline = time_pairs(_pair_runs(list(PAIRS), kinds, size), rounds, per_round)
    summary = _summary(headline)
    for c, m in summary["ms_per_frame"].items():
        configs[c]["ms_per_frame"] = m
        configs[c]["fps"] = round(1000.0 / m, 1)
    ratios = summary["ratio_improved_over_standard"]
    denormals = _denormals(size, rounds, per_round, headline, kinds)
    lite_kind = kinds["lite"]
    with denormals_flushed(True):
        wide_ms, lite_alt_ms = _time_rounds([_runner(_model(WIDE_PAIR[0], size), size),
                                             _runner(_model(WIDE_PAIR[1], size, lite_kind), size)],
                                            lite_n)
        configs[WIDE_PAIR[0]]["ms_per_frame"] = round(statistics.median(wide_ms), 2)
        configs[WIDE_PAIR[0]]["fps"] = round(1000.0 / statistics.median(wide_ms), 1)
        wide_rounds = _quartiles([w / n for w, n in zip(wide_ms, lite_alt_ms, strict=True)])
        bf16 = None
        if bf16_supported() and not quick:
            bf16_t = time_pairs(_pair_runs(list(PAIRS), kinds, size, bf16=True), rounds, per_round)
            s16 = _summary(bf16_t)
            bf16 = {"ms_per_frame": s16["ms_per_frame"],
                    "ratio_improved_over_standard": s16["ratio_improved_over_standard"],
                    "ratio_spread": s16["ratio_spread"],
                    "ratio_rounds": {w: t["per_frame"] for w, t in bf16_t.items()}}
        # end to end (letterbox a 640×480 frame, network, decode, threshold, NMS)
        det = Detector(_model(WIDE_PAIR[1], size, lite_kind), input_size=size[0],
                       input_height=size[1])
        frame = np.random.default_rng(0).integers(0, 255, (480, 640, 3), dtype=np.uint8)
        det_wide = Detector(_model(WIDE_PAIR[0], size), input_size=size[0],
                            input_height=size[1])
        e2e, e2e_wide = _time_pair([lambda: det.detect(frame), lambda: det_wide.detect(frame)],
                                   lite_n)
        if bf16 is not None:
            det16 = Detector(_model(WIDE_PAIR[1], size, lite_kind), input_size=size[0],
                             input_height=size[1], precision="bf16")
            bf16["e2e_ms_per_frame_640x480"] = {"yolov3-paddy-lite": round(
                _time_pair([lambda: det16.detect(frame)], lite_n)[0], 2)}
        runtimes = _time_runtimes(size, frame, lite_n, threads)
    flop_ratios = {w: round(configs[s]["gflops"] / configs[i]["gflops"], 3)
                   for w, (i, s) in PAIRS.items()}
    lite_ms = configs["yolov3-paddy-lite"]["ms_per_frame"]
    steady = all(t["spread"]["max"] - t["ratio"] <= SPREAD_GOAL
                 and t["ratio"] - t["spread"]["min"] <= SPREAD_GOAL for t in headline.values())
    return {
        "size": size_text(*size), "threads": threads, "device": "cpu",
        "timing": ("median ms of network + decode, batch 1, BN fused, channels-last, "
                   "inference_mode, denormals flushed; configs in alternation over rounds"),
        "rounds": rounds, "repeats_per_round": per_round, "quick": quick,
        "weights": kinds,
        "trained_weights": {c: p.name for c in CONFIGS if (p := trained_weights(c))},
        "configs": configs,
        "ratio_improved_over_standard": ratios,
        "ratio_spread": summary["ratio_spread"],
        "ratio_rounds": {w: t["per_frame"] for w, t in headline.items()},
        "gflops_ratio_improved_over_standard": flop_ratios,
        "denormals": denormals,
        "bf16": bf16,
        "e2e_ms_per_frame_640x480": {"yolov3-paddy-lite": round(e2e, 2),
                                     WIDE_PAIR[0]: round(e2e_wide, 2)},
        # wide ms / lite ms per frame pair (> 1: the wide model is slower), and end to end
        "ratio_wide_over_lite": {"network": wide_rounds,
                                 "e2e": round(e2e_wide / e2e, 3)},
        "runtimes": runtimes,
        "goals": {"ratio_full_ge_1.30": ratios["full"] >= 1.30,
                  "ratio_lite_ge_1.30": ratios["lite"] >= 1.30,
                  "ratio_rounds_within_0.02": steady,
                  "lite_fps_ge_30": lite_ms <= 1000.0 / 30.0,
                  "lite_e2e_le_25ms": e2e <= 25.0, "wide_e2e_le_25ms": e2e_wide <= 25.0,
                  "lite_onnxruntime_e2e_le_25ms": (None if runtimes is None else
                      runtimes["e2e_ms_per_frame_640x480"]["onnxruntime"] <= 25.0)},
    }


def main(args: argparse.Namespace) -> int:
    """Entry point of ``perception bench detector`` (args: ``size``, ``json_out``,
    ``repeats``, ``rounds``, ``quick``)."""
    size = parse_input_size(getattr(args, "size", 416) or 416, "--size")
    rounds = getattr(args, "rounds", None)
    result = benchmark(size, getattr(args, "repeats", None),
                       rounds=DEFAULT_ROUNDS if rounds is None else rounds,
                       quick=bool(getattr(args, "quick", False)))
    text = json.dumps(result, indent=2)
    print(text)
    out = getattr(args, "json_out", None)
    if out:
        write_text_atomic(out, text + "\n")
    return 0
