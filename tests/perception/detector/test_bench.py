"""``perception bench detector``: alternated rounds, the ratio's spread, trained weights
where shipped and denormals flushed (both reported), and the JSON keys other tools read."""

from __future__ import annotations

import json
from types import SimpleNamespace

import pytest
import torch

from perception import assets, timing
from perception.cli import main
from perception.detector import bench
from perception.detector.model import build_model
from perception.detector.weights import save_weights

INTERFACE_KEYS = {"params", "residual_blocks", "grids", "gflops", "ms_per_frame"}


class FakeClock:
    """``time.perf_counter`` that moves only when a fake network runs."""

    def __init__(self) -> None:
        self.now = 0.0
        self.calls: list[str] = []

    def __call__(self) -> float:
        return self.now

    def run(self, name: str, seconds: float):
        def call() -> None:
            self.now += seconds
            self.calls.append(name)
        return call


def test_time_pairs_alternates_and_reports_the_spread(monkeypatch) -> None:
    clock = FakeClock()
    monkeypatch.setattr(timing.time, "perf_counter", clock)  # the benchmark clock
    pairs = {"full": (clock.run("fi", 0.010), clock.run("fs", 0.013)),
             "lite": (clock.run("li", 0.002), clock.run("ls", 0.003))}
    out = bench.time_pairs(pairs, rounds=3, repeats={"full": 2, "lite": 1})
    timed = clock.calls[4 * bench.WARMUP:]  # after the warm-up of each callable
    # per round: the full pair alternated twice, then the lite pair once
    assert timed == ["fi", "fs", "fi", "fs", "li", "ls"] * 3
    assert out["full"]["improved_ms"] == pytest.approx(10.0)
    assert out["full"]["ratio"] == pytest.approx(1.3)
    assert out["lite"]["ratio"] == pytest.approx(1.5)
    spread = out["lite"]["spread"]
    assert spread["min"] == spread["median"] == spread["max"] == pytest.approx(1.5)
    assert len(spread["rounds"]) == 3
    assert out["full"]["per_frame"]["rounds"] == 6


def test_spread_is_median_min_max_over_rounds() -> None:
    assert bench.spread([1.31, 1.27, 1.35]) == {"median": 1.31, "min": 1.27, "max": 1.35,
                                                "rounds": [1.31, 1.27, 1.35]}


def test_denormals_are_flushed_inside_the_block_only() -> None:
    tiny = torch.tensor([1e-39], dtype=torch.float32)  # a float32 denormal
    with bench.denormals_flushed(True) as honoured:
        inside = float((tiny * 1.0)[0])
    after = float((tiny * 1.0)[0])
    if honoured:
        assert inside == 0.0
    assert after == pytest.approx(1e-39, rel=1e-3)


def test_trained_weights_are_used_where_both_of_a_pair_ship(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(assets, "MODELS_DIR", tmp_path)
    assert bench._pair_kind("lite") == "random" and bench.trained_weights("yolov3-lite") is None
    save_weights(build_model("yolov3-paddy-lite"), tmp_path / "yolov3-paddy-lite.pt",
                 ["person", "water_buffalo"])
    assert bench._pair_kind("lite") == "random"  # the standard model has none
    save_weights(build_model("yolov3-lite"), tmp_path / "yolov3-lite.pt",
                 ["person", "water_buffalo"])
    assert bench._pair_kind("lite") == "trained" and bench._pair_kind("full") == "random"
    loaded = bench._model("yolov3-lite", (64, 64), "trained")
    assert loaded.config.name == "yolov3-lite"
    # random networks are seeded by their name: every run times the same numbers
    a, b = bench._model("yolov3-lite", (64, 64)), bench._model("yolov3-lite", (64, 64))
    assert all(torch.equal(x, y) for x, y in zip(a.state_dict().values(),
                                                 b.state_dict().values(), strict=True))


def test_benchmark_json_layout(monkeypatch) -> None:
    """The whole report's layout on fake networks of known cost (the improved 1.0 ms, the
    standard 1.3 ms a frame); the slow test below times the real ones."""
    clock = FakeClock()
    monkeypatch.setattr(timing.time, "perf_counter", clock)  # the benchmark clock
    cost = {"yolov3-paddy": 0.010, "yolov3": 0.013, "yolov3-paddy-lite": 0.001,
            "yolov3-lite": 0.0013, "yolov3-paddy-lite-wide": 0.0015}
    built: list[tuple[str, str]] = []

    def fake_model(name, size, kind="random"):
        built.append((name, kind))
        return SimpleNamespace(config=SimpleNamespace(name=name))

    class FakeDetector:
        def __init__(self, model, **_: object) -> None:
            self.detect = lambda frame: clock.run(model.config.name, cost[model.config.name])()

    monkeypatch.setattr(bench, "_model", fake_model)
    monkeypatch.setattr(bench, "_runner", lambda model, size, bf16=False: clock.run(
        model.config.name, cost[model.config.name]))
    monkeypatch.setattr(bench, "Detector", FakeDetector)
    monkeypatch.setattr(bench, "_describe", lambda name, size: {"params": 1, "residual_blocks": 1,
                                                                "grids": [2], "gflops": 1.0})
    monkeypatch.setattr(bench, "_time_runtimes", lambda *a: None)
    data = bench.benchmark(64, repeats=2, rounds=3, quick=True, threads=torch.get_num_threads())
    for name in ("yolov3", "yolov3-paddy", "yolov3-paddy-lite", "yolov3-lite"):
        assert set(data["configs"][name]) >= INTERFACE_KEYS
    assert data["configs"]["yolov3-paddy-lite"]["ms_per_frame"] == pytest.approx(1.0)
    assert data["ratio_improved_over_standard"] == {"full": 1.3, "lite": 1.3}
    assert data["ratio_spread"]["lite"] == {"median": 1.3, "min": 1.3, "max": 1.3,
                                            "rounds": [1.3, 1.3, 1.3]}
    assert data["rounds"] == 3 and data["quick"] is True and data["bf16"] is None
    assert data["goals"]["ratio_rounds_within_0.02"] is True
    # shipped: both lite files, not the full-width ones
    assert data["weights"] == {"full": "random", "lite": "trained"}
    assert data["trained_weights"]["yolov3-lite"] == "yolov3-lite.pt"
    assert ("yolov3-lite", "trained") in built and ("yolov3", "trained") not in built
    den = data["denormals"]
    assert isinstance(den["flush_supported"], bool)
    assert set(den["flushed"]) == set(den["unflushed"]) == {"random", "trained"}
    for mode in ("flushed", "unflushed"):
        assert set(den[mode]["random"]["ms_per_frame"]) == set(cost) - {"yolov3-paddy-lite-wide"}
        assert set(den[mode]["trained"]["ratio_improved_over_standard"]) == {"lite"}
    assert data["ratio_wide_over_lite"]["network"]["median"] == pytest.approx(1.5)
    assert data["e2e_ms_per_frame_640x480"] == {"yolov3-paddy-lite": 1.0,
                                                "yolov3-paddy-lite-wide": 1.5}
    assert set(data["goals"]) >= {"ratio_full_ge_1.30", "ratio_lite_ge_1.30",
                                  "lite_e2e_le_25ms", "lite_onnxruntime_e2e_le_25ms"}
    assert data["goals"]["lite_onnxruntime_e2e_le_25ms"] is None
    json.dumps(data)


def test_bench_refuses_zero_rounds(capsys) -> None:
    assert main(["bench", "detector", "--size", "64", "--rounds", "0"]) == 2
    err = capsys.readouterr().err
    assert "--rounds" in err and "Traceback" not in err


@pytest.mark.slow
def test_bench_cli_json_keys(tmp_path, capsys) -> None:
    """Every config, onnxruntime included, through ``perception bench detector``."""
    out = tmp_path / "b.json"
    assert main(["bench", "detector", "--size", "64", "--repeats", "1", "--rounds", "2",
                 "--quick", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert json.loads(capsys.readouterr().out) == data
    for name in ("yolov3", "yolov3-paddy", "yolov3-paddy-lite", "yolov3-lite"):
        assert set(data["configs"][name]) >= INTERFACE_KEYS
    assert data["configs"]["yolov3-paddy"]["residual_blocks"] == 23
    assert data["configs"]["yolov3-paddy"]["grids"] == [2, 4]
    assert set(data["ratio_improved_over_standard"]) == {"full", "lite"}
    assert data["weights"] == {"full": "random", "lite": "trained"}
    assert set(data["denormals"]["unflushed"]["random"]["ms_per_frame"]) == {
        "yolov3", "yolov3-paddy", "yolov3-paddy-lite", "yolov3-lite"}
    assert data["configs"]["yolov3-paddy-lite-wide"]["params"] > data["configs"]["yolov3-paddy-lite"]["params"]
    assert set(data["e2e_ms_per_frame_640x480"]) == {"yolov3-paddy-lite", "yolov3-paddy-lite-wide"}
    assert set(data["ratio_wide_over_lite"]) == {"network", "e2e"}
    assert data["ratio_wide_over_lite"]["network"]["rounds"] == 2
    runtimes = data["runtimes"]  # onnx and onnxruntime come with `make install`
    # trained weights are timed at their own input, with the int8 model the stack runs
    assert runtimes["size"] == "512x384" and runtimes["weights"] == "trained"
    assert set(runtimes["e2e_ms_per_frame_640x480"]) == {"torch", "onnxruntime",
                                                          "onnxruntime_int8"}
    assert runtimes["one_thread_ratio_fp32_over_int8"] > 0
    assert runtimes["ratio_torch_over_onnxruntime"] > 0
    assert isinstance(data["goals"]["lite_onnxruntime_e2e_le_25ms"], bool)
