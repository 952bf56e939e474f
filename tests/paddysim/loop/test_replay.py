"""Replay: the tracker on a recorded run's det.txt writes the same tracks.txt byte for byte,
at hundreds of frames a second; sweeps of tracker settings over recorded runs; clear errors
for folders that are not recorded runs."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from paddysim.cli import main as paddysim_main
from paddysim.loop import pipeline, runner
from paddysim.loop.replay import replay_run
from paddysim.scenario import load_scenario

FILES = ("tracks.txt", "det.txt", "gt.txt", "gt.jsonl")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    """A 60-frame oracle run with noise, misses and false positives (so that the tracker has
    work to do) and appearance features from the shipped encoder."""
    scenario = load_scenario("two_farmers_overlap")
    config = pipeline.default_config()
    config["detector"]["kind"] = "oracle"
    config["oracle"].update(box_noise=0.05, miss_rate=0.15, false_positives=0.3)
    out = tmp_path_factory.mktemp("recorded") / "run"
    runner.run(scenario, out, runner.RunOptions(frames=60, video=False, progress=False,
                                                plots=False), pipeline.build(config, scenario.seed))
    return out


def test_replay_reproduces_the_run_byte_for_byte(recorded, tmp_path):
    report = replay_run(recorded, tmp_path / "replay", pipeline.default_config(),
                        runner.RunOptions(progress=False))
    original = json.loads((recorded / "report.json").read_text())
    for name in FILES:
        assert (tmp_path / "replay" / name).read_bytes() == (recorded / name).read_bytes(), name
    assert len((recorded / "tracks.txt").read_text().splitlines()) > 60
    assert report["tracking"] == original["tracking"]
    assert report["detection"]["mIoU"] == pytest.approx(original["detection"]["mIoU"], abs=1e-3)
    # its speed (≥ 500 frames/s unloaded) is `paddysim bench loop`'s to report: a timed
    # assertion fails on a loaded machine
    assert report["timing"]["replay"] is True and report["timing"]["e2e_fps"] > 0
    assert report["perception"]["detector"] == "replay:run"
    assert report["perception"]["encoder"] == "recorded"
    assert not (tmp_path / "replay" / "video.mp4").exists()


def test_other_tracker_settings_change_the_tracks(recorded, tmp_path):
    config = pipeline.default_config()
    config["tracker"].update(n_init=1, max_age=1)
    replay_run(recorded, tmp_path / "other", config, runner.RunOptions(progress=False))
    assert (tmp_path / "other" / "tracks.txt").read_bytes() != \
        (recorded / "tracks.txt").read_bytes()


def test_runs_record_their_perception_settings(recorded, tmp_path):
    """report.json names the settings that produced det.txt; a replay keeps the recorded
    detector's and names the tracker settings it ran with."""
    settings = json.loads((recorded / "report.json").read_text())["perception"]["settings"]
    assert settings["detector"]["kind"] == "oracle"
    assert settings["oracle"]["box_noise"] == 0.05 and settings["oracle"]["miss_rate"] == 0.15
    assert settings["tracker"]["max_age"] == 30
    config = pipeline.default_config()
    config["tracker"]["max_age"] = 5
    report = replay_run(recorded, tmp_path / "replay", config, runner.RunOptions(progress=False))
    replayed = report["perception"]["settings"]
    assert replayed["detector"] == settings["detector"] and replayed["tracker"]["max_age"] == 5
    assert replayed["replay"] == str(recorded)
    # a YOLO run left at the shipped weights names the file
    yolo = pipeline.recorded_settings(pipeline.default_config())["detector"]
    assert yolo["weights"] == str(pipeline.DEFAULT_WEIGHTS)
    odd = pipeline.default_config()
    odd["tracker"]["max_age"] = np.int64(12)  # from Python, not JSON: still recorded
    odd["detector"]["options"]["path"] = Path("x.bin")
    recorded_odd = pipeline.recorded_settings(odd)
    assert recorded_odd["tracker"]["max_age"] == "12"
    assert recorded_odd["detector"]["options"]["path"] == "x.bin"


def test_a_run_without_detections_replays(recorded, tmp_path):
    """An empty field records an empty det.txt: its replay has no tracks and no error."""
    empty = tmp_path / "empty"
    shutil.copytree(recorded, empty)
    (empty / "det.txt").write_text("")
    report = replay_run(empty, tmp_path / "replay", pipeline.default_config(),
                        runner.RunOptions(progress=False))
    assert (tmp_path / "replay" / "tracks.txt").read_text() == ""
    assert report["tracking"]["num_tracker_ids"] == 0 and report["tracking"]["num_gt_ids"] == 2


def test_the_cli_replays(recorded, tmp_path, capsys):
    out = tmp_path / "cli"
    assert paddysim_main(["run", "scenario", "two_farmers_overlap", "--replay", str(recorded),
                          "--out", str(out), "--quiet"]) == 0
    assert "replay" in capsys.readouterr().out
    assert (out / "tracks.txt").read_bytes() == (recorded / "tracks.txt").read_bytes()


@pytest.mark.parametrize("change, args, words", [
    ("det.txt", [], ["lacks det.txt"]),
    ("bad-det", [], ["det.txt, line 2", "'w' (column 5)"]),
    (None, ["--detector", "oracle"], ["--detector changes what was recorded"]),
    (None, ["--tracker", "none"], ["needs a tracker"]),
    ("scenario", [], ["recorded from scenario 'two_farmers_overlap', not 'crossing_farmer'"]),
])
def test_bad_replays_are_refused_clearly(recorded, tmp_path, capsys, change, args, words):
    run = tmp_path / "copy"
    shutil.copytree(recorded, run)
    name = "two_farmers_overlap"
    if change == "det.txt":
        (run / "det.txt").unlink()
    elif change == "bad-det":
        lines = (run / "det.txt").read_text().splitlines()
        parts = lines[1].split(",")
        parts[4] = "-5"
        lines[1] = ",".join(parts)
        (run / "det.txt").write_text("\n".join(lines) + "\n")
    elif change == "scenario":
        name = "crossing_farmer"
    code = paddysim_main(["run", "scenario", name, "--replay", str(run), "--out",
                          str(tmp_path / "out"), "--quiet", *args])
    err = capsys.readouterr().err
    assert code == 2 and all(w in err for w in words), err
    assert "Traceback" not in err


def test_sweep_replay_plans_and_runs_tracker_settings(recorded, tmp_path):
    from paddysim.sweep import make_plan
    from paddysim.sweep.worker import run_one
    from perception.errors import InputError

    plan = make_plan([], tmp_path / "sweep", settings=["tracker.max_age=1,30"],
                     replay=[str(recorded)])
    assert len(plan.specs) == 2 and all(s.replay for s in plan.specs)
    rows = [run_one(spec) for spec in plan.specs]
    assert [r["status"] for r in rows] == ["ok", "ok"]
    default = next(r for r in rows if r["tracker.max_age"] == 30)
    original = json.loads((recorded / "report.json").read_text())["tracking"]
    assert default["IDF1"] == pytest.approx(original["IDF1"], abs=1e-6)
    # each row names its recorded run and the detector weights that recorded it (none here:
    # the oracle), so that replays of runs of two detectors can be told apart
    assert {r["replay"] for r in rows} == {str(recorded)}
    assert {r["recorded.detector.weights"] for r in rows} == {""}
    # a folder holding runs (a suite's output) replays every run under it
    suite = tmp_path / "suite"
    shutil.copytree(recorded, suite / "a" / "two_farmers_overlap")
    shutil.copytree(recorded, suite / "b" / "two_farmers_overlap")
    whole = make_plan([], tmp_path / "s4", settings=["tracker.max_age=1,30"], replay=[str(suite)])
    assert sorted({s.labels["replay"] for s in whole.specs}) == [
        str(suite / "a" / "two_farmers_overlap"), str(suite / "b" / "two_farmers_overlap")]
    assert len(whole.specs) == 4
    with pytest.raises(InputError, match="neither a recorded run nor a folder holding any"):
        (tmp_path / "no-runs" / "sub").mkdir(parents=True)
        make_plan([], tmp_path / "s5", replay=[str(tmp_path / "no-runs")])
    with pytest.raises(InputError, match="tracker settings only"):
        make_plan([], tmp_path / "s2", settings=["oracle.box_noise=0.1"], replay=[str(recorded)])
    with pytest.raises(InputError, match="instead of --scenarios"):
        make_plan(["crossing_farmer"], tmp_path / "s3", replay=[str(recorded)])
