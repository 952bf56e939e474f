"""A short headless run of crossing_farmer, and determinism of the ground truth."""

from __future__ import annotations

import json
import subprocess
import sys

from paddysim.loop import runner
from paddysim.scenario import load_scenario


def _run(tmp_path, name, seed=None, frames=15):
    scenario = load_scenario("crossing_farmer").with_overrides(seed=seed)
    out = tmp_path / name
    runner.run(scenario, out, runner.RunOptions(frames=frames, video=False, progress=False))
    return out


def test_same_seed_gives_identical_gt_and_another_seed_differs(tmp_path):
    a = _run(tmp_path, "a")
    b = _run(tmp_path, "b")
    c = _run(tmp_path, "c", seed=8)
    assert (a / "gt.txt").read_bytes() == (b / "gt.txt").read_bytes()
    assert (a / "gt.jsonl").read_bytes() == (b / "gt.jsonl").read_bytes()
    assert (a / "gt.txt").read_bytes() != (c / "gt.txt").read_bytes()


def test_cli_run_writes_the_run_folder(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "paddysim.cli", "run", "scenario",
                           "crossing_farmer", "--frames", "30", "--out", str(out),
                           "--detector", "oracle"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert f"run folder: {out}" in proc.stdout
    for name in ("scenario.yaml", "gt.txt", "gt.jsonl", "video.mp4", "report.json", "det.txt",
                 "tracks.txt", "iou_per_frame.png", "track_timeline.png"):
        assert (out / name).is_file(), name
    report = json.loads((out / "report.json").read_text())
    assert report["scenario"] == "crossing_farmer" and report["frames"] == 30
    assert report["timing"]["render_fps"] > 0 and "sim_step_ms" in report["timing"]
    rows = [r.split(",") for r in (out / "gt.txt").read_text().splitlines()]
    assert rows and all(len(r) == 9 and r[1] == "1" and r[7] == "1" for r in rows)
    frames = [int(r[0]) for r in rows]
    assert frames == sorted(frames) and frames[0] >= 1
    # the farmer crosses the path: it moves from left to right across the image
    xs = [float(r[2]) for r in rows]
    assert xs[-1] < xs[0]
    # the resolved scenario reloads as a scenario file
    from paddysim.scenario import load_scenario as load
    assert load(str(out / "scenario.yaml")).seed == 7
