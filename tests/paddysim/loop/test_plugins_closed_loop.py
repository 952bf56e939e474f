"""Plug-ins in the closed loop: the worked example package under examples/, by file path
in-process (fast) and installed with pip, from the command line (slow); errors raised in
the perception worker come back with the plug-in's name."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from paddysim.cli import main as paddysim_main
from paddysim.loop import pipeline, runner
from paddysim.loop.overlap import OverlappedPerception
from paddysim.scenario import load_scenario
from perception.errors import InputError

ROOT = Path(__file__).resolve().parents[3]
EXAMPLE = ROOT / "examples" / "paddy_plugins"
MODULES = EXAMPLE / "paddy_plugins"


def _oracle_config() -> dict:
    config = pipeline.default_config()
    config["detector"]["kind"] = "oracle"
    return config


def test_example_tracker_and_encoder_run_in_the_loop(tmp_path):
    config = _oracle_config()
    config["tracker"]["kind"] = f"python:{MODULES / 'tracker.py'}:make_tracker"
    config["encoder"]["kind"] = f"python:{MODULES / 'encoder.py'}:make_encoder"
    scenario = load_scenario("crossing_farmer")
    report = runner.run(scenario, tmp_path / "run", runner.RunOptions(
        frames=30, video=False, progress=False, plots=False), pipeline.build(config, 7))
    assert report["perception"]["tracker"].endswith("tracker.py:make_tracker")
    assert report["perception"]["encoder"].endswith("encoder.py:make_encoder")
    trk = report["tracking"]
    assert trk["IDSW"] == 0 and trk["MOTA"] > 0.9  # a clean oracle: one farmer, one id
    rows = (tmp_path / "run" / "det.txt").read_text().splitlines()
    assert len(rows) >= 25 and len(rows[0].split(",")) == 10 + 6  # the 6-D colour features


def test_a_plugin_error_in_the_worker_comes_back_with_its_name(tmp_path):
    bad = tmp_path / "flaky.py"
    bad.write_text("class T:\n    def update(self, b, f, i):\n        raise KeyError('lost')\n"
                   "def make(config):\n    return T()\n")
    config = _oracle_config()
    config["tracker"]["kind"] = f"python:{bad}:make"
    scenario = load_scenario("crossing_farmer")
    stage = OverlappedPerception(config, scenario.seed)
    with pytest.raises(InputError, match=r"tracker plug-in .*flaky.py:make: update\(\) raised "
                                         "KeyError: 'lost'"):
        runner.run(scenario, tmp_path / "run", runner.RunOptions(
            frames=5, video=False, progress=False, plots=False), stage)


def test_a_plugin_that_does_not_load_in_the_worker_is_bad_input(tmp_path, capsys):
    code = paddysim_main(["run", "scenario", "crossing_farmer", "--frames", "2", "--no-video",
                          "--quiet", "--detector", "oracle", "--out", str(tmp_path / "r"),
                          "--tracker", "python:no_such_pkg_xyz.trk:make"])
    err = capsys.readouterr().err
    assert code == 2 and "tracker.kind: 'python:no_such_pkg_xyz.trk:make': cannot import" in err
    assert "Traceback" not in err


@pytest.mark.slow
def test_the_installed_example_package_runs_from_the_command_line(tmp_path):
    """pip-install examples/paddy_plugins, run its detector, tracker and encoder; with
    ``min_height`` 0 its detector is the built-in YOLO in float32, so det.txt equals the
    built-in's at that precision."""
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--no-build-isolation", "--no-index", "--target", str(target),
                    str(EXAMPLE)], check=True)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(target), str(ROOT)])}
    common = ["-m", "paddysim.cli", "run", "scenario", "crossing_farmer", "--frames", "20",
              "--no-video", "--quiet"]
    plug = [sys.executable, *common, "--out", str(tmp_path / "plug"),
            "--detector", "python:paddy_plugins.detector:make_detector",
            "--tracker", "python:paddy_plugins.tracker:make_tracker",
            "--encoder", "python:paddy_plugins.encoder:make_encoder"]
    subprocess.run(plug, check=True, env=env, cwd=tmp_path)
    # the plug-in runs the float network: the built-in's int8 default would differ
    subprocess.run([sys.executable, *common, "--out", str(tmp_path / "builtin"),
                    "--tracker", "none", "--set", "detector.precision=fp32"], check=True,
                   env=env, cwd=tmp_path)
    report = json.loads((tmp_path / "plug" / "report.json").read_text())
    assert report["perception"]["detector"] == "paddy_plugins.detector:make_detector"
    assert report["tracking"]["MOTA"] > 0.8
    strip = [",".join(r.split(",")[:10]) for r in
             (tmp_path / "plug" / "det.txt").read_text().splitlines()]
    assert strip == (tmp_path / "builtin" / "det.txt").read_text().splitlines()
