"""``paddysim bench loop``: the closed loop end to end at 640x480 with the lite detector,
per stage, inline and overlapped (perception in a worker beside the renderer) in one run.

Uses the shipped ``yolov3-paddy-lite`` weights, or an untrained network of the same
config when none are shipped (the same arithmetic, so the same time; marked in the JSON).
Goal: >= 15 FPS end to end on 2 CPU cores.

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

GOAL_FPS = 15.0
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


def main(args: argparse.Namespace) -> int:
    frames = args.repeats or 80
    scenario = load_scenario("crossing_farmer")
    result = {"benchmark": "loop", "scenario": scenario.name, "frames": frames,
              "size": "640x480", "detector": "yolov3-paddy-lite", "modes": {}}
    with tempfile.TemporaryDirectory() as tmp:
        weights, origin = _weights(Path(tmp))
        result["weights"] = origin
        for mode, overlap in (("inline", False), ("overlapped", True)):
            config = pipeline.default_config()
            config["detector"]["weights"] = weights
            report = runner.run(scenario, Path(tmp) / mode,
                                runner.RunOptions(frames=frames, video=True, progress=False),
                                make_perception(config, scenario.seed, overlap))
            result["modes"][mode] = report["timing"]
        result["replay"] = _replay(Path(tmp) / "inline", Path(tmp) / "replay")
    inline, over = result["modes"]["inline"], result["modes"]["overlapped"]
    result["overlap_speedup"] = round(over["e2e_fps"] / max(inline["e2e_fps"], 1e-9), 3)
    best = max(inline["e2e_fps"], over["e2e_fps"])
    result["goal"] = {"e2e_fps": GOAL_FPS, "best_e2e_fps": best, "met": best >= GOAL_FPS}
    result["replay"]["goal"] = {"fps": REPLAY_GOAL_FPS,
                                "met": result["replay"]["loop_fps"] >= REPLAY_GOAL_FPS}
    result["machine"] = machine()
    return emit(result, args.json_out)
