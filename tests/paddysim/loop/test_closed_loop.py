"""Closed loop: oracle perception, scoring in the report, video colours, the suite gate."""

from __future__ import annotations

import json
import subprocess
import sys

import imageio.v2 as iio
import numpy as np
import pytest
import yaml

from paddysim.loop import pipeline, runner
from paddysim.scenario import load_scenario


def _run(tmp_path, name="crossing_farmer", frames=40, settings=None, video=False):
    scenario = load_scenario(name)
    config = pipeline.default_config()
    config["detector"]["kind"] = "oracle"
    for key, value in (settings or {}).items():
        pipeline.set_dotted(config, key, value)
    out = tmp_path / name
    report = runner.run(scenario, out, runner.RunOptions(frames=frames, video=video,
                                                         progress=False, draw_gt=False),
                        pipeline.build(config, scenario.seed))
    return out, report


def test_zero_noise_oracle_gives_miou_one_and_no_id_switch(tmp_path):
    out, report = _run(tmp_path, frames=120)
    det, trk = report["detection"], report["tracking"]
    assert det["mIoU"] == pytest.approx(1.0) and det["AP50"] == pytest.approx(1.0)
    assert trk["IDSW"] == 0 and trk["FP"] == 0
    # deep SORT outputs confirmed tracks only: the first n_init - 1 = 2 frames are misses
    assert trk["FN"] == 2
    for key in ("render_fps", "detect_ms", "track_ms", "encode_ms", "e2e_fps"):
        assert key in report["timing"]
    ids = {line.split(",")[1] for line in (out / "tracks.txt").read_text().splitlines()}
    assert ids == {"1"}
    assert (out / "iou_per_frame.png").is_file() and (out / "track_timeline.png").is_file()


def test_oracle_noise_and_misses_lower_the_scores(tmp_path):
    _, clean = _run(tmp_path / "a", frames=60)
    _, noisy = _run(tmp_path / "b", frames=60, settings={"oracle.box_noise": 0.08,
                                                         "oracle.miss_rate": 0.3})
    assert noisy["detection"]["mIoU"] < clean["detection"]["mIoU"] - 0.05
    assert noisy["detection"]["recall"] < 0.85


def test_video_has_the_paper_colours_where_the_boxes_are(tmp_path):
    out, _ = _run(tmp_path, frames=12, video=True)
    frames = [f for f in iio.get_reader(str(out / "video.mp4"), format="FFMPEG")]  # noqa: C416

    def last_row(name):
        return [float(v) for v in (out / name).read_text().splitlines()[-1].split(",")[:6]]

    frame_no, _, x, y, w, h = last_row("det.txt")
    img = frames[int(frame_no) - 1].astype(int)

    def column(x_px, y1, y2):
        return img[int(y1) + 4:int(y2) - 4, int(round(x_px)) - 1:int(round(x_px)) + 2]

    def share(pixels, test):
        return test(pixels.reshape(-1, 3)).mean()

    is_blue = lambda p: (p[:, 2] > 110) & (p[:, 2] > p[:, 0] + 60) & (p[:, 2] > p[:, 1] + 60)  # noqa: E731,E501
    is_white = lambda p: (p > 170).all(axis=1)  # noqa: E731
    is_green = lambda p: (p[:, 1] > 170) & (p[:, 0] < 120) & (p[:, 2] < 120)  # noqa: E731
    assert share(column(x, y, y + h), is_blue) > 0.25  # detection: blue
    tf, _, tx, ty, tw, th = last_row("tracks.txt")
    assert tf == frame_no
    assert share(column(tx, ty, ty + th), is_white) > 0.25  # track: white
    label = img[max(0, int(ty) - 16):int(ty), int(tx):int(tx + tw) + 60]
    assert is_green(label.reshape(-1, 3)).sum() > 10  # ID and centre point: green


def _suite_scenario(tmp_path, name: str, expect: dict) -> str:
    data = yaml.safe_load(open(load_scenario("crossing_farmer").source))
    data["duration"] = 2.0
    data["expect"] = expect
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_suite_exit_codes_tables_and_junit(tmp_path):
    good = _suite_scenario(tmp_path, "good", {"detection.mIoU": {"min": 0.99},
                                              "tracking.IDSW": {"max": 0}})
    bad = _suite_scenario(tmp_path, "bad", {"tracking.IDSW": {"max": -1},
                                            "detection.mIoU": {"min": 0.5}})
    base = [sys.executable, "-m", "paddysim.cli", "suite", "--detector", "oracle", "--quiet"]
    ok = subprocess.run(base + ["--scenarios", good, "--out", str(tmp_path / "s1")],
                        capture_output=True, text=True, timeout=300)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert "good" in ok.stdout and "pass" in ok.stdout
    junit = tmp_path / "junit.xml"
    fail = subprocess.run(base + ["--scenarios", f"{good},{bad}", "--out", str(tmp_path / "s2"),
                                  "--junit", str(junit)], capture_output=True, text=True,
                          timeout=300)
    assert fail.returncode == 1
    assert "FAILED bad: tracking.IDSW = 0, expected <= -1" in fail.stdout
    xml = junit.read_text()
    assert 'tests="2" failures="1"' in xml and 'name="bad"' in xml and "<failure" in xml
    summary = json.loads((tmp_path / "s2" / "summary.json").read_text())
    assert [s["passed"] for s in summary["scenarios"]] == [True, False]
    assert "✗" in (tmp_path / "s2" / "summary.md").read_text()


def test_suite_bad_tag_exits_2(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "paddysim.cli", "suite", "--tag", "nope"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "nope" in proc.stderr and "Traceback" not in proc.stderr


def test_pipeline_rejects_unknown_settings():
    from perception.errors import InputError

    config = pipeline.default_config()
    with pytest.raises(InputError, match="max_agee"):
        pipeline.set_dotted(config, "tracker.max_agee", 3)
    with pytest.raises(InputError, match="nope"):
        pipeline.merge_config({"nope": 1})
    config["detector"]["weights"] = "/does/not/exist.pt"
    with pytest.raises(InputError, match="exist.pt"):
        pipeline.build(config, 0)
    config = pipeline.default_config()
    config["detector"]["precision"] = "fp16"
    with pytest.raises(InputError, match="detector.precision: 'fp16'"):
        pipeline.build(config, 0)


def test_track_video_on_simulated_footage_scores_against_gt(tmp_path):
    """The standalone stack on a video file (an untrained detector: it runs, writes, scores)."""
    torch = pytest.importorskip("torch")
    from perception.detector import build_model
    from perception.detector.weights import save_weights

    out, _ = _run(tmp_path, frames=8, video=True)
    torch.manual_seed(0)
    weights = tmp_path / "untrained.pt"
    save_weights(build_model("yolov3-paddy-lite").eval(), weights, ["person", "water_buffalo"])
    dest = tmp_path / "tv"
    proc = subprocess.run([sys.executable, "-m", "perception.cli", "track-video",
                           str(out / "video.mp4"), "--weights", str(weights), "--out", str(dest),
                           "--gt", str(out / "gt.txt")], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    report = json.loads((dest / "report.json").read_text())
    assert report["frames"] == 8 and "tracking" in report and "detection" in report
    assert (dest / "video.mp4").stat().st_size > 0
    assert np.isfinite(report["tracking"]["MOTA"])


def test_overlapped_perception_gives_the_same_outputs_as_inline(tmp_path):
    from paddysim.loop.overlap import OverlappedPerception

    scenario = load_scenario("two_farmers_overlap")
    config = pipeline.default_config()
    config["detector"]["kind"] = "oracle"
    config["oracle"].update(box_noise=0.03, miss_rate=0.1)
    options = runner.RunOptions(frames=30, video=False, progress=False, plots=False)
    a = runner.run(scenario, tmp_path / "inline", options, pipeline.build(config, 11))
    b = runner.run(scenario, tmp_path / "over", options, OverlappedPerception(config, 11))
    for name in ("det.txt", "tracks.txt"):
        assert (tmp_path / "inline" / name).read_bytes() == (tmp_path / "over" / name).read_bytes()
    assert a["tracking"] == b["tracking"] and b["timing"]["overlapped"] is True
    assert b["timing"]["detect_ms"] >= 0.0
    # where each core's time went: the main process's parts add up to the loop's wall time
    # per frame (to the resolution of the clock), and the worker was busy on every frame
    for timing in (a["timing"], b["timing"]):
        main = timing["main_ms"]
        assert set(main) == {"source", "perception", "output"}
        assert sum(main.values()) == pytest.approx(1000 / timing["e2e_fps"], rel=0.02)
    worker = b["timing"]["worker_ms"]
    assert worker["busy"] > 0 and worker["idle"] >= 0
    assert "worker_ms" not in a["timing"]


@pytest.mark.slow
def test_bf16_detector_finds_the_same_farmer(tmp_path):
    """The shipped detector in bfloat16 on rendered frames: the boxes of float32, nearly."""
    from perception.boxes import iou_xywh as box_iou_xywh
    from perception.detector.detector import bf16_supported

    if not bf16_supported():
        pytest.skip("this CPU has no native bfloat16")
    scenario = load_scenario("crossing_farmer")
    rows = {}
    for precision in ("fp32", "bf16"):
        config = pipeline.default_config()
        config["detector"]["precision"] = precision
        config["tracker"]["kind"] = "none"
        out = tmp_path / precision
        runner.run(scenario, out, runner.RunOptions(frames=40, video=False, progress=False,
                                                    plots=False), pipeline.build(config, 0))
        rows[precision] = np.loadtxt(out / "det.txt", delimiter=",", ndmin=2)
    a, b = rows["fp32"], rows["bf16"]
    assert len(a) >= 30  # the farmer is in view: the test compares real detections
    assert abs(len(a) - len(b)) <= 2  # a box at the threshold may flip
    matched = []
    for frame in np.unique(a[:, 0]):
        fa, fb = a[a[:, 0] == frame, 2:6], b[b[:, 0] == frame, 2:6]
        if len(fa) and len(fb):
            matched.extend(box_iou_xywh(fa, fb).max(axis=1))
    # nearly every box is the same box; one near a decision (a duplicate kept or merged by
    # NMS) may move, so the test bounds the share rather than the worst frame
    matched = np.asarray(matched)
    assert len(matched) >= 30 and np.median(matched) > 0.97 and (matched > 0.9).mean() >= 0.9
