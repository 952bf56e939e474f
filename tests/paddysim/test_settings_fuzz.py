"""Bad settings on every settings surface: exit 2 (or InputError from Python), one
paragraph naming the key, no traceback, nothing written, and fast (before a world is
built)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from paddysim.cli import main as paddysim_main
from perception.cli import main as perception_main
from perception.errors import InputError

# (setting, the key the message must name); the examples first
BAD_SETS = [
    ("tracker.max_age=abc", "tracker.max_age"),
    ("tracker.max_age=2.5", "tracker.max_age"),
    ("tracker.max_age=30.0", "tracker.max_age"),
    ("tracker.max_age=0", "tracker.max_age"),
    ("tracker.max_age=true", "tracker.max_age"),
    ("tracker.min_confidence=.nan", "tracker.min_confidence"),
    ("tracker.min_confidence=.inf", "tracker.min_confidence"),
    ("tracker.min_confidence=1.5", "tracker.min_confidence"),
    ("tracker.n_init=1e30", "tracker.n_init"),
    ("tracker.n_init=0", "tracker.n_init"),
    ("tracker.nn_budget=0", "tracker.nn_budget"),
    ("tracker.nn_budget=-5", "tracker.nn_budget"),
    ("tracker.max_iou_distance=-0.1", "tracker.max_iou_distance"),
    ("tracker.max_cosine_distance=abc", "tracker.max_cosine_distance"),
    ("tracker.ema_alpha=1", "tracker.ema_alpha"),
    ("tracker.nsa=maybe", "tracker.nsa"),
    ("tracker.ego_motion=1", "tracker.ego_motion"),
    ("tracker.kind=sortx", "tracker.kind"),
    ("tracker.colour=1", "colour"),
    ("detector.conf_threshold=-1", "detector.conf_threshold"),
    ("detector.conf_threshold=-.inf", "detector.conf_threshold"),
    ("detector.nms_iou=2", "detector.nms_iou"),
    ("detector.box_merge=1", "detector.box_merge"),
    ("detector.threads=0", "detector.threads"),
    ("detector.threads=1.5", "detector.threads"),
    ("detector.precision=fp16", "detector.precision"),
    ("detector.runtime=tensorrt", "detector.runtime"),
    ("detector.input_size=100x3", "detector.input_size"),
    ("detector.kind=yolo9", "detector.kind"),
    ("encoder.kind=sift", "encoder.kind"),
    ("encoder.threads=-1", "encoder.threads"),
    ("oracle.miss_rate=2", "oracle.miss_rate"),
    ("oracle.miss_rate=.nan", "oracle.miss_rate"),
    ("oracle.box_noise=-0.5", "oracle.box_noise"),
    ("oracle.false_positives=1e9", "oracle.false_positives"),
    ("oracle.score=abc", "oracle.score"),
    ("oracle.min_height=-1", "oracle.min_height"),
    ("nope.key=1", "nope.key"),
]
RUN_SETS = BAD_SETS + [("detector.options=3", "detector.options"),
                       ("tracker=3", "tracker")]


@pytest.fixture(scope="module", autouse=True)
def _imported() -> None:
    """The CLIs' modules imported once, so that the timings below are the checks' own."""
    from paddysim.cli import build_parser
    from paddysim.envs import paddy_avoid  # noqa: F401
    from perception.tracking import mot_app  # noqa: F401

    build_parser()


def _expect_exit_2(argv: list[str], key: str, capsys, main=paddysim_main) -> str:
    t0 = time.perf_counter()
    assert main(argv) == 2
    assert time.perf_counter() - t0 < 2.0  # fails before any world is built
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    # one paragraph naming the key (argparse's own refusals end its usage with one)
    assert key in err.strip().splitlines()[-1], err
    return err


@pytest.mark.parametrize("setting, key", RUN_SETS)
def test_run_set(setting: str, key: str, tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    _expect_exit_2(["run", "scenario", "crossing_farmer", "--frames", "2", "--out", str(out),
                    "--set", setting], key, capsys)
    assert not out.exists()


@pytest.mark.parametrize("setting, key", BAD_SETS[::2])
def test_suite_set(setting: str, key: str, tmp_path: Path, capsys) -> None:
    out = tmp_path / "suite"
    _expect_exit_2(["suite", "--out", str(out), "--set", setting], key, capsys)
    assert not out.exists()


@pytest.mark.parametrize("setting, key", [
    *BAD_SETS[1::2],
    ("tracker.max_age=15,abc", "tracker.max_age"),
    ("oracle.miss_rate=0.1,2", "oracle.miss_rate"),
    ("tracker.min_confidence=0.3,.nan", "tracker.min_confidence"),
])
def test_sweep_set(setting: str, key: str, tmp_path: Path, capsys) -> None:
    out = tmp_path / "sweep"
    _expect_exit_2(["sweep", "--scenarios", "crossing_farmer", "--out", str(out), "--set",
                    setting], key, capsys)
    assert not out.exists()


def test_sweep_rows_are_checked_with_their_tracker_kind(tmp_path: Path, capsys) -> None:
    from paddysim.sweep.grid import check_rows, parse_settings

    check_rows(parse_settings(["tracker.kind=sort", "tracker.max_age=0"]))
    with pytest.raises(InputError, match="tracker.max_age: 0"):
        check_rows(parse_settings(["tracker.kind=sort,deepsort", "tracker.max_age=0"]))


@pytest.mark.parametrize("flags, key", [
    (["--max-age", "0"], "--max-age"),
    (["--max-age", "2.5"], "--max-age"),
    (["--n-init", "0"], "--n-init"),
    (["--min-confidence", "nan"], "--min-confidence"),
    (["--min-confidence", "-1"], "--min-confidence"),
    (["--max-iou-distance", "inf"], "--max-iou-distance"),
    (["--max-cosine-distance", "3"], "--max-cosine-distance"),
    (["--nms-max-overlap", "2"], "--nms-max-overlap"),
    (["--min-detection-height", "-3"], "--min-detection-height"),
    (["--nn-budget", "-2"], "--nn-budget"),
    (["--lambda-motion", "1.5"], "--lambda-motion"),
    (["--tracker", "sortx"], "--tracker"),
    (["--tracker", "sort", "--max-iou-distance", "7"], "--max-iou-distance"),
    (["--preset", "fast"], "--preset"),
])
def test_perception_track_flags(flags: list[str], key: str, tmp_path: Path, capsys) -> None:
    det = tmp_path / "det.txt"
    det.write_text("1,-1,1,2,3,4,0.9,-1,-1,-1\n")
    out = tmp_path / "h.txt"
    _expect_exit_2(["track", "--dets", str(det), "--out", str(out), *flags], key, capsys,
                   main=perception_main)
    assert not out.exists()


@pytest.mark.parametrize("kwargs, key", [
    ({"max_obstacles": 2.0}, "max_obstacles"),
    ({"max_obstacles": 0}, "max_obstacles"),
    ({"max_obstacles": True}, "max_obstacles"),
    ({"v_max": float("nan")}, "v_max"),
    ({"v_max": 5}, "v_max"),
    ({"time_limit": float("inf")}, "time_limit"),
    ({"image_size": [10, 10]}, "image_size"),
    ({"image_size": [160.0, 120]}, "image_size"),
    ({"action_delay": -1}, "action_delay"),
    ({"policy_frequency": 0}, "policy_frequency"),
    ({"memory": "yes"}, "memory"),
    ({"reflections": 1}, "reflections"),
    ({"reward": {"ttc": float("nan")}}, "reward.ttc"),
    ({"reward": {"ttc_horizon": -1}}, "reward.ttc_horizon"),
    ({"randomize": {"speed_jitter": 0.95}}, "randomize.speed_jitter"),
    ({"step_aside": {"enabled": 1}}, "step_aside.enabled"),
    ({"collision": {"safety_radius": "far"}}, "collision.safety_radius"),
    ({"perception": {"tracker": {"max_age": "abc"}}}, "perception.tracker.max_age"),
    ({"perception": {"oracle": {"miss_rate": 2}}}, "perception.oracle.miss_rate"),
    ({"perception": {"pem": 3}}, "perception.pem"),
    ({"perception": 7}, "perception"),
    ({"action": "teleport"}, "action"),
    ({"action": "continuous-normalized"}, "action"),
    ({"obs_layout": "vector"}, "obs_layout"),
    ({"obs_layout": None}, "obs_layout"),
    ({"obs_layout": True}, "obs_layout"),
])
def test_env_kwargs(kwargs: dict, key: str) -> None:
    from paddysim.envs.paddy_avoid import PaddyAvoidEnv

    t0 = time.perf_counter()
    with pytest.raises(InputError) as err:
        PaddyAvoidEnv(scenario="crossing_farmer", **kwargs)
    assert time.perf_counter() - t0 < 2.0
    assert key in str(err.value) and "PaddyAvoid config" in str(err.value), str(err.value)


PLUGIN = '''
from perception.settings import Setting

OPTIONS = {"min_iou": Setting("float", 0.3, "IoU a match needs", minimum=0.0, maximum=1.0),
           "window": Setting("int", 5, "frames", minimum=1)}


class _T:
    def __init__(self, options):
        self.options = options

    def update(self, boxes, features, image):
        return []


def make(config):
    return _T(config["options"])
'''


@pytest.fixture
def plugin(tmp_path: Path) -> str:
    path = tmp_path / "opt_plugin.py"
    path.write_text(PLUGIN)
    return f"python:{path}:make"


def test_plugin_options_defaults_are_filled(plugin: str) -> None:
    from perception.tracking.registry import build_tracker

    tracker = build_tracker(plugin, {"options": {"window": 9}})
    assert tracker.tracker.options == {"min_iou": 0.3, "window": 9}


@pytest.mark.parametrize("options, key", [
    ({"min_iou": 2}, "tracker.options.min_iou"),
    ({"min_iou": float("nan")}, "tracker.options.min_iou"),
    ({"min_iou": "high"}, "tracker.options.min_iou"),
    ({"window": 2.5}, "tracker.options.window"),
    ({"window": 0}, "tracker.options.window"),
    ({"windw": 3}, "'windw'"),
])
def test_plugin_options(options: dict, key: str, plugin: str) -> None:
    from perception.tracking.registry import build_tracker

    with pytest.raises(InputError) as err:
        build_tracker(plugin, {"options": options})
    assert key in str(err.value) and "opt_plugin.py" in str(err.value), str(err.value)


def test_plugin_options_from_the_command_line(plugin: str, tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    _expect_exit_2(["run", "scenario", "crossing_farmer", "--frames", "2", "--no-overlap",
                    "--detector", "oracle", "--tracker", plugin, "--out", str(out), "--set",
                    "tracker.options.window=0"], "tracker.options.window", capsys)
    assert not out.exists()


def test_settings_command(capsys) -> None:
    assert paddysim_main(["settings", "tracker"]) == 0
    text = capsys.readouterr().out
    assert "min_confidence" in text and "preset reference" in text
    assert paddysim_main(["settings", "nope"]) == 2
    assert "known: detector, tracker" in capsys.readouterr().err
    import json

    assert paddysim_main(["settings", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == {"detector", "tracker", "encoder", "oracle", "camera", "env",
                         "reward", "pem", "sweep"}


def test_docs_settings_md_is_the_generated_table(capsys) -> None:
    assert paddysim_main(["settings", "--markdown"]) == 0
    generated = capsys.readouterr().out
    committed = (Path(__file__).resolve().parents[2] / "docs" / "settings.md").read_text()
    assert committed == generated, "regenerate: paddysim settings --markdown > docs/settings.md"
