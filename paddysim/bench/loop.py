"""``paddysim bench loop``: the closed loop end to end at 640x480 with the lite detector,
per stage, inline and overlapped (perception in a worker beside the renderer) in one run.

Uses the shipped ``yolov3-paddy-lite`` weights, or an untrained network of the same
config when none are shipped (the same arithmetic, so the same time; marked in the JSON).
Goals on 2 CPU cores: >= 25 FPS end to end overlapped with video, >= 30 without.

``modes``: the default settings inline and overlapped (``timing`` of each report.json,
with ``main_ms``: the main process's ms per frame making frames, in perception — for the
overlapped run, waiting for the worker — and writing output). ``cores``: the overlapped
run's two cores, busy and idle ms per frame (main: render + ground truth + output busy,
waiting for perception idle; worker: its ``worker_ms``). ``runtimes``: the A/B of the
detector's and encoder's runtime (torch, onnxruntime), overlapped, with and without video.

``replay``: deep SORT again on the inline run's recorded det.txt (``paddysim run --replay``):
frames per second of the loop and of the whole replay (reading the files and scoring
included), and whether it wrote the same tracks.txt byte for byte. Goal: >= 500 FPS.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from paddysim.bench.common import emit, machine
from paddysim.commands.run import make_perception
from paddysim.loop import pipeline, runner
from paddysim.scenario import load_scenario

GOAL_FPS = 25.0
GOAL_NO_VIDEO_FPS = 30.0
REPLAY_GOAL_FPS = 500.0


def _weights(tmp: Path) -> tuple[str, str]:
    if pipeline.DEFAULT_WEIGHTS.is_file():
        return str(pipeline.DEFAULT_WEIGHTS), "shipped"
    import torch

    from perception.detector import build_model
    from perception.detector.weights import save_weights

    torch.manual_seed(0)
    path = tmp / "untrained-lite.pt"
    save_weights(build_model("yolov3-paddy-lite").eval(), path, ["person", "water_buffalo"])
    return str(path), "untrained (timing only)"


def _replay(recorded: Path, out: Path) -> dict:
    """Replay ``recorded`` with the default tracker settings into ``out``."""
    import time

    from paddysim.loop.replay import replay_run

    t0 = time.perf_counter()
    report = replay_run(recorded, out, pipeline.default_config(),
                        runner.RunOptions(progress=False, plots=False))
    wall = time.perf_counter() - t0
    same = (out / "tracks.txt").read_bytes() == (recorded / "tracks.txt").read_bytes()
    return {"frames": report["frames"], "loop_fps": report["timing"]["e2e_fps"],
            "total_fps": round(report["frames"] / max(wall, 1e-9), 1),
            "track_ms": report["timing"]["track_ms"], "tracks_identical": same}


def _run(scenario, out: Path, weights: str, frames: int, overlap: bool, video: bool = True,
         runtime: str | None = None) -> dict:
    config = pipeline.default_config()
    config["detector"]["weights"] = weights
    if runtime is not None:
        config["detector"]["runtime"] = config["encoder"]["runtime"] = runtime
    report = runner.run(scenario, out, runner.RunOptions(frames=frames, video=video,
                                                         progress=False),
                        make_perception(config, scenario.seed, overlap))
    return report["timing"]


def _cores(timing: dict) -> dict:
    """Busy and idle ms per frame of the overlapped run's two cores."""
    main = timing.get("main_ms", {})
    worker = timing.get("worker_ms", {})
    return {"main": {"busy_ms": round(main.get("source", 0.0) + main.get("output", 0.0), 2),
                     "idle_ms": main.get("perception"), "stages_ms": main},
            "worker": {"busy_ms": worker.get("busy"), "idle_ms": worker.get("idle"),
                       "stages_ms": {k: timing.get(k) for k in ("detect_ms", "encode_ms",
                                                               "track_ms")}}}


def main(args: argparse.Namespace) -> int:
    from perception.build import onnxruntime_installed

    frames = args.repeats or 80
    scenario = load_scenario("crossing_farmer")
    result = {"benchmark": "loop", "scenario": scenario.name, "frames": frames,
              "size": "640x480", "detector": "yolov3-paddy-lite", "modes": {}}
    with tempfile.TemporaryDirectory() as tmp:
        weights, origin = _weights(Path(tmp))
        result["weights"] = origin
        for mode, overlap in (("inline", False), ("overlapped", True)):
            result["modes"][mode] = _run(scenario, Path(tmp) / mode, weights, frames, overlap)
        result["replay"] = _replay(Path(tmp) / "inline", Path(tmp) / "replay")
        runtimes = ("torch", "onnxruntime") if onnxruntime_installed() else ("torch",)
        result["runtimes"] = {}
        for runtime in runtimes:
            with_video = _run(scenario, Path(tmp) / f"{runtime}-v", weights, frames, True,
                              True, runtime)
            without = _run(scenario, Path(tmp) / f"{runtime}-n", weights, frames, True,
                           False, runtime)
            result["runtimes"][runtime] = {
                "e2e_fps": with_video["e2e_fps"], "no_video_fps": without["e2e_fps"],
                **{k: with_video.get(k) for k in ("render_ms", "detect_ms", "encode_ms")},
                "cores": _cores(with_video)}
    inline, over = result["modes"]["inline"], result["modes"]["overlapped"]
    result["cores"] = _cores(over)
    result["overlap_speedup"] = round(over["e2e_fps"] / max(inline["e2e_fps"], 1e-9), 3)
    best = max(inline["e2e_fps"], over["e2e_fps"])
    no_video = max(r["no_video_fps"] for r in result["runtimes"].values())
    result["goal"] = {"e2e_fps": GOAL_FPS, "best_e2e_fps": best, "met": best >= GOAL_FPS,
                      "no_video_fps": GOAL_NO_VIDEO_FPS, "best_no_video_fps": no_video,
                      "no_video_met": no_video >= GOAL_NO_VIDEO_FPS}
    result["replay"]["goal"] = {"fps": REPLAY_GOAL_FPS,
                                "met": result["replay"]["loop_fps"] >= REPLAY_GOAL_FPS}
    result["machine"] = machine()
    return emit(result, args.json_out)
