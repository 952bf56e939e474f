"""Bad files through the real ``paddysim`` command line: every reader refuses each one with
exit code 2, one paragraph naming the file and the field, and no traceback; YAML bombs and
deep nesting fail in well under two seconds; ids past 2^53 stay apart; valid files read as
before."""

from __future__ import annotations

import io
import json
import os
import time
import zipfile
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml
from cli_checks import refused, scenario_file_refused

from paddysim.cli import main
from paddysim.pem.model import DEFAULT_FILE
from paddysim.scenario import load_scenario
from perception.yamlio import parse_yaml

SCENARIO = "crossing_farmer"


# ---------------------------------------------------------------- scenario YAML
def _bomb(levels: int = 9) -> str:
    text = 'a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]\n'
    for i in range(1, levels + 1):
        text += f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]\n"
    return text


GOOD_ACTOR = "actors:\n  - kind: farmer\n    start: [5.0, 2.0]\n"
SCENARIO_CASES: dict[str, tuple[bytes | str, list[str]]] = {
    "alias-bomb": (_bomb(), ["alias"]),
    "deep-flow-list": ("x: " + "[" * 10000 + "]" * 10000 + "\n", ["nested deeper"]),
    "deep-flow-map": ("x: " + "{a: " * 5000 + "1" + "}" * 5000 + "\n", ["nested deeper"]),
    "deep-block": ("x:\n" + "".join("  " * i + "- \n" for i in range(1, 200)),
                   ["nested deeper"]),
    "self-alias": ("tags: &t [a, *t]\n", ["contain"]),
    "not-utf8": (b"description: caf\xe9\n", ["not UTF-8", "line 1"]),
    "too-large": ("description: '" + "x" * (1 << 20) + "'\n", ["bytes"]),
    "long-integer": ("seed: " + "9" * 5000 + "\n", ["not valid YAML"]),
    "python-tag": ("seed: !!python/object/apply:os.system ['true']\n", ["not valid YAML"]),
    "duplicate-key": ("duration: 2.0\nduration: 3.0\n", ["line 2", "duration", "twice"]),
    "list-key": ("? [a, b]\n: 1\n", ["key must be a plain value"]),
    "syntax": ("duration: [1, 2\n", ["not valid YAML"]),
    "top-level-list": ("- 1\n- 2\n", ["expected a mapping"]),
    "unknown-key": ("durashun: 2.0\n", ["durashun", "unknown key"]),
    "duration-string": ("duration: abc\n", ["field duration", "expected a number"]),
    "duration-nan": ("duration: .nan\n", ["field duration", "finite"]),
    "seed-negative": ("seed: -1\n", ["field seed", "minimum"]),
    "seed-fraction": ("seed: 1.5\n", ["field seed", "integer"]),
    "actor-kind": ("actors:\n  - kind: cat\n    start: [1.0, 2.0]\n", ["actors[0].kind"]),
    "start-three": ("actors:\n  - kind: farmer\n    start: [1.0, 2.0, 3.0]\n",
                    ["actors[0].start", "2 numbers"]),
    "tab-indent": ("camera:\n\twidth: 640\n", ["not valid YAML"]),
    "rgb-range": ("field:\n  water_rgb: [2.0, 0.1, 0.1]\n", ["field.water_rgb", "0..1"]),
    # scene conditions (paddysim.sensors.conditions)
    "conditions-string": ("conditions: low_sun\n", ["field conditions", "mapping"]),
    "conditions-unknown": ("conditions: {fog: 1}\n", ["conditions.fog", "unknown key"]),
    "conditions-preset": ("conditions: {preset: dusk}\n", ["conditions.preset", "not one of"]),
    "conditions-elevation": ("conditions: {sun_elevation_deg: 95}\n",
                             ["conditions.sun_elevation_deg", "maximum"]),
    "conditions-azimuth": ("conditions: {sun_azimuth_deg: -200}\n",
                           ["conditions.sun_azimuth_deg", "minimum"]),
    "conditions-light-rgb": ("conditions: {light_color: [1.2, 0.5, 0.5]}\n",
                             ["conditions.light_color", "0..1"]),
    "conditions-light-short": ("conditions: {light_color: [1, 1]}\n",
                               ["conditions.light_color", "3 numbers"]),
    "conditions-intensity": ("conditions: {light_intensity: -0.1}\n",
                             ["conditions.light_intensity", "minimum"]),
    "conditions-intensity-nan": ("conditions: {light_intensity: .nan}\n",
                                 ["conditions.light_intensity", "finite"]),
    "conditions-sky": ("conditions: {sky_zenith: blue}\n", ["conditions.sky_zenith", "3 numbers"]),
    "conditions-horizon": ("conditions: {sky_horizon: [0.5, 0.5, -0.1]}\n",
                           ["conditions.sky_horizon", "0..1"]),
    "conditions-shadows": ("conditions: {shadows: 1}\n", ["conditions.shadows", "true or false"]),
    "conditions-ambient": ("conditions: {ambient: 1.5}\n", ["conditions.ambient", "maximum"]),
    "conditions-glare": ("conditions: {glare: 3}\n", ["conditions.glare", "maximum"]),
    "conditions-glare-spread": ("conditions: {glare_spread_deg: 0}\n",
                                ["conditions.glare_spread_deg", "minimum"]),
    "conditions-haze-number": ("conditions: {haze: 0.5}\n", ["conditions.haze", "mapping"]),
    "conditions-haze-key": ("conditions: {haze: {colour: [1, 1, 1]}}\n",
                            ["conditions.haze.colour", "unknown key"]),
    "conditions-haze-density": ("conditions: {haze: {density: 2}}\n",
                                ["conditions.haze.density", "maximum"]),
    "conditions-haze-rgb": ("conditions: {haze: {color: [0.5, 0.5]}}\n",
                            ["conditions.haze.color", "3 numbers"]),
    "conditions-gain": ("conditions: {exposure: {gain: 0}}\n",
                        ["conditions.exposure.gain", "minimum"]),
    "conditions-gamma": ("conditions: {exposure: {gamma: 10}}\n",
                         ["conditions.exposure.gamma", "maximum"]),
    "conditions-contrast": ("conditions: {exposure: {contrast: abc}}\n",
                            ["conditions.exposure.contrast", "expected a number"]),
    "conditions-saturation": ("conditions: {exposure: {saturation: -1}}\n",
                              ["conditions.exposure.saturation", "minimum"]),
    "conditions-noise": ("conditions: {exposure: {noise: 100}}\n",
                         ["conditions.exposure.noise", "maximum"]),
}


@pytest.mark.parametrize("case", sorted(SCENARIO_CASES))
def test_bad_scenario_files_are_refused(tmp_path, capsys, warm, case):
    text, words = SCENARIO_CASES[case]
    scenario_file_refused(main, capsys, tmp_path, case, text, *words)


def test_yaml_reads_the_shipped_scenarios_as_before():
    """The one YAML reader gives what PyYAML's safe loader with 1.2 floats gave."""
    import re

    class Old(yaml.SafeLoader):
        pass

    Old.add_implicit_resolver("tag:yaml.org,2002:float",
                              re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)$"),
                              list("-+0123456789."))
    shipped = sorted((Path(__file__).resolve().parents[2] / "scenarios").glob("*.yaml"))
    assert shipped
    for path in shipped:
        text = path.read_text(encoding="utf-8")
        value, lines = parse_yaml(text, str(path))
        assert value == yaml.load(text, Loader=Old)  # noqa: S506 - a SafeLoader subclass
        assert lines[()] >= 1


def test_aliases_within_the_limit_still_read():
    value, _ = parse_yaml("base: &b [1.0, 2.0]\nother: *b\nn: 1e3\n", "x.yaml")
    assert value == {"base": [1.0, 2.0], "other": [1.0, 2.0], "n": 1000.0}


# ---------------------------------------------------------------- MOTChallenge rows
GT_ROW = "1,1,10,20,30,40,1,1,0.9"
TRK_ROW = "1,1,10,20,30,40,1,-1,-1,-1"
DET_ROW = "1,-1,10,20,30,40,0.9,1,-1,-1"
BIG = 2 ** 53


def _row(base: str, col: int, value: str) -> str:
    parts = base.split(",")
    parts[col] = value
    return ",".join(parts)


MOT_CASES: dict[str, tuple[str, bytes | str, list[str]]] = {
    "gt-id-fraction": ("gt", _row(GT_ROW, 1, "1.5"), ["'id' (column 2)", "integer id"]),
    "gt-id-past-int64": ("gt", _row(GT_ROW, 1, str(2 ** 63)), ["'id' (column 2)"]),
    "gt-id-float-spelling": ("gt", _row(GT_ROW, 1, f"{BIG + 1}.0"), ["'id' (column 2)"]),
    "gt-id-negative": ("gt", _row(GT_ROW, 1, "-3"), ["'id' (column 2)"]),
    "gt-id-text": ("gt", _row(GT_ROW, 1, "abc"), ["'id' (column 2)"]),
    "gt-frame-zero": ("gt", _row(GT_ROW, 0, "0"), ["'frame' (column 1)"]),
    "gt-frame-huge": ("gt", _row(GT_ROW, 0, "100000000"), ["'frame' (column 1)", "10000000"]),
    "gt-frame-fraction": ("gt", _row(GT_ROW, 0, "1.5"), ["'frame' (column 1)"]),
    "gt-frame-text": ("gt", _row(GT_ROW, 0, "one"), ["'frame' (column 1)"]),
    "gt-x-nan": ("gt", _row(GT_ROW, 2, "nan"), ["'x' (column 3)", "finite"]),
    "gt-w-inf": ("gt", _row(GT_ROW, 4, "inf"), ["'w' (column 5)"]),
    "gt-w-negative": ("gt", _row(GT_ROW, 4, "-1"), ["'w' (column 5)"]),
    "gt-h-negative": ("gt", _row(GT_ROW, 5, "-0.5"), ["'h' (column 6)"]),
    "gt-class-fraction": ("gt", _row(GT_ROW, 7, "1.5"), ["'class' (column 8)"]),
    "gt-class-unknown": ("gt", _row(GT_ROW, 7, "99"), ["'class' (column 8)"]),
    "gt-active-two": ("gt", _row(GT_ROW, 6, "2"), ["'active' (column 7)"]),
    "gt-visibility-over-one": ("gt", _row(GT_ROW, 8, "1.5"), ["'visibility' (column 9)"]),
    "gt-five-columns": ("gt", "1,1,10,20,30", ["5 fields", "at least 6"]),
    "gt-not-utf8": ("gt", GT_ROW.encode() + b"\n1,2,3,4,5,6,1,1,\xff\n", ["not UTF-8",
                                                                          "line 2"]),
    "gt-duplicate-id": ("gt", GT_ROW + "\n" + GT_ROW, ["line 2", "occurs twice"]),
    "gt-big-ids-duplicate": ("gt", _row(GT_ROW, 1, str(BIG + 1)) + "\n"
                             + _row(GT_ROW, 1, str(BIG + 1)), ["occurs twice",
                                                               str(BIG + 1)]),
    "tracks-id-fraction": ("tracks", _row(TRK_ROW, 1, "2.5"), ["'id' (column 2)"]),
    "tracks-frame-zero": ("tracks", _row(TRK_ROW, 0, "0"), ["'frame' (column 1)"]),
    "tracks-class-unknown": ("tracks", _row(TRK_ROW, 7, "5"), ["'class' (column 8)"]),
    "tracks-conf-nan": ("tracks", _row(TRK_ROW, 6, "nan"), ["'conf' (column 7)"]),
    "tracks-h-text": ("tracks", _row(TRK_ROW, 5, "x"), ["'h' (column 6)", "a number"]),
    "tracks-three-columns": ("tracks", "1,2,3", ["3 fields"]),
    "tracks-not-utf8": ("tracks", b"\xfe\xff1,1,1,1,1,1\n", ["not UTF-8"]),
    "tracks-duplicate-id": ("tracks", TRK_ROW + "\n" + TRK_ROW, ["occurs twice"]),
    "tracks-frame-huge": ("tracks", _row(TRK_ROW, 0, "1e9"), ["'frame' (column 1)"]),
    "dets-frame-negative": ("dets", _row(DET_ROW, 0, "-1"), ["'frame' (column 1)"]),
    "dets-class-unknown": ("dets", _row(DET_ROW, 7, "3"), ["'class' (column 8)"]),
    "dets-w-negative": ("dets", _row(DET_ROW, 4, "-2"), ["'w' (column 5)"]),
    "dets-x-inf": ("dets", _row(DET_ROW, 2, "-inf"), ["'x' (column 3)"]),
}


@pytest.mark.parametrize("case", sorted(MOT_CASES))
def test_bad_mot_files_are_refused_by_score(tmp_path, capsys, case):
    kind, text, words = MOT_CASES[case]
    files = {"gt": GT_ROW + "\n", "tracks": TRK_ROW + "\n", "dets": DET_ROW + "\n"}
    paths = {}
    for name, good in files.items():
        body = text if name == kind else good
        paths[name] = tmp_path / f"{name}-{case}.txt"
        paths[name].write_bytes(body if isinstance(body, bytes) else (body + "\n").encode())
    code = main(["score", "--gt", str(paths["gt"]), "--tracks", str(paths["tracks"]),
                 "--dets", str(paths["dets"])])
    refused(capsys, code, paths[kind].name, *words)


def test_a_missing_tracks_file_is_named(tmp_path, capsys):
    gt = tmp_path / "gt.txt"
    gt.write_text(GT_ROW + "\n")
    code = main(["score", "--gt", str(gt), "--tracks", str(tmp_path / "nope.txt")])
    refused(capsys, code, "nope.txt", "no such")


def test_ids_past_2_53_stay_two_ids(tmp_path, capsys):
    gt, trk, out = tmp_path / "gt.txt", tmp_path / "tracks.txt", tmp_path / "s.json"
    rows = [f"{f},{BIG + k},{10 + 50 * k},20,30,40,1,1,1" for f in (1, 2) for k in (0, 1)]
    gt.write_text("\n".join(rows) + "\n")
    trk.write_text("\n".join(r.rsplit(",", 3)[0] + ",1,-1,-1,-1" for r in rows) + "\n")
    assert main(["score", "--gt", str(gt), "--tracks", str(trk), "--json", str(out)]) == 0
    tracking = json.loads(out.read_text())["tracking"]
    assert tracking["num_gt_ids"] == 2 and tracking["num_tracker_ids"] == 2
    assert tracking["IDF1"] == 1.0 and tracking["IDSW"] == 0


def test_tracks_on_other_frames_score_as_misses_with_a_note(tmp_path, capsys):
    gt, trk, out = tmp_path / "gt.txt", tmp_path / "tracks.txt", tmp_path / "s.json"
    gt.write_text("".join(f"{f},1,10,10,20,40,1,1,1\n" for f in range(1, 6)))
    trk.write_text("".join(f"{f},1,10,10,20,40,1,-1,-1,-1\n" for f in range(1001, 1006)))
    assert main(["score", "--gt", str(gt), "--tracks", str(trk), "--json", str(out)]) == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err and "gt.txt" in err and "tracks.txt" in err
    assert "no frame in common" in err
    tracking = json.loads(out.read_text())["tracking"]
    assert tracking["FN"] == 5 and tracking["FP"] == 5 and tracking["HOTA"] == 0.0
    assert tracking["MOTA"] == -1.0


# ---------------------------------------------------------------- replay run folders
def _gt_record(frame: int = 1, actor: int = 1, **change) -> dict:
    rec = {"frame": frame, "actor_id": actor, "class_name": "person",
           "visible_box": [100.0, 100.0, 140.0, 200.0],
           "amodal_box": [100.0, 100.0, 140.0, 200.0], "visibility": 0.9,
           "truncation": 0.0, "visible_pixels": 2000, "distance": 6.0,
           "ground_xy": [1.0, 2.0], "velocity": [0.0, 0.5], "posture": "walk"}
    rec.update(change)
    return rec


def _run_folder(root: Path, frames: int = 3) -> Path:
    """A hand-made recorded run of ``frames`` frames of the crossing_farmer scenario."""
    d = root / "run"
    d.mkdir()
    (d / "scenario.yaml").write_text(load_scenario(SCENARIO).to_yaml())
    (d / "report.json").write_text(json.dumps({"scenario": SCENARIO, "frames": frames}))
    (d / "det.txt").write_text("".join(f"{f},-1,101.00,100.00,40.00,100.00,0.9000,1,-1,-1\n"
                                       for f in range(1, frames + 1)))
    (d / "gt.jsonl").write_text("".join(json.dumps(_gt_record(f)) + "\n"
                                        for f in range(1, frames + 1)))
    (d / "tracks.txt").write_text("".join(f"{f},7,104.00,100.00,40.00,100.00,1,-1,-1,-1\n"
                                          for f in range(1, frames + 1)))
    return d


def _jsonl(*records) -> str:
    return "".join((r if isinstance(r, str) else json.dumps(r)) + "\n" for r in records)


REPLAY_CASES: dict[str, tuple[str, bytes | str, list[str]]] = {
    "gt-not-utf8": ("gt.jsonl", json.dumps(_gt_record()).encode().replace(b"walk", b"w\xe4lk"),
                    ["not UTF-8", "line 1"]),
    "gt-frame-string": ("gt.jsonl", _jsonl(_gt_record(frame="1")), ["line 1", "'frame'"]),
    "gt-two-number-box": ("gt.jsonl", _jsonl(_gt_record(visible_box=[1.0, 2.0])),
                          ["line 1", "'visible_box'"]),
    "gt-frame-zero": ("gt.jsonl", _jsonl(_gt_record(frame=0)), ["'frame'"]),
    "gt-frame-float": ("gt.jsonl", _jsonl(_gt_record(frame=1.0)), ["'frame'"]),
    "gt-frame-past-report": ("gt.jsonl", _jsonl(_gt_record(frame=9)), ["'frame'",
                                                                       "frames 1 to 3"]),
    "gt-not-json": ("gt.jsonl", _jsonl(_gt_record(), "{frame: 1"), ["line 2",
                                                                   "not valid JSON"]),
    "gt-array": ("gt.jsonl", _jsonl([1, 2, 3]), ["line 1", "JSON object"]),
    "gt-missing-field": ("gt.jsonl", _jsonl({k: v for k, v in _gt_record().items()
                                             if k != "posture"}), ["'posture'", "missing"]),
    "gt-unknown-field": ("gt.jsonl", _jsonl(_gt_record(colour="red")), ["'colour'"]),
    "gt-visibility-nan": ("gt.jsonl", _jsonl(_gt_record()).replace('"visibility": 0.9',
                                                                  '"visibility": NaN'),
                          ["'visibility'"]),
    "gt-visibility-two": ("gt.jsonl", _jsonl(_gt_record(visibility=2)), ["'visibility'"]),
    "gt-class-unknown": ("gt.jsonl", _jsonl(_gt_record(class_name="cat")), ["'class_name'"]),
    "gt-actor-negative": ("gt.jsonl", _jsonl(_gt_record(actor_id=-1)), ["'actor_id'"]),
    "gt-actor-text": ("gt.jsonl", _jsonl(_gt_record(actor_id="x")), ["'actor_id'"]),
    "gt-box-reversed": ("gt.jsonl", _jsonl(_gt_record(amodal_box=[50.0, 0.0, 10.0, 9.0])),
                        ["'amodal_box'", "x2 >= x1"]),
    "gt-duplicate-actor": ("gt.jsonl", _jsonl(_gt_record(), _gt_record()), ["line 2",
                                                                            "twice"]),
    "gt-deep-json": ("gt.jsonl", "[" * 100000 + "]" * 100000 + "\n", ["line 1"]),
    "gt-distance-inf": ("gt.jsonl", _jsonl(_gt_record()).replace('"distance": 6.0',
                                                                '"distance": Infinity'),
                        ["'distance'"]),
    "gt-pixels-fraction": ("gt.jsonl", _jsonl(_gt_record(visible_pixels=3.5)),
                           ["'visible_pixels'"]),
    "report-frames-huge": ("report.json", json.dumps({"frames": 10 ** 11}), ["'frames'",
                                                                             "10000000"]),
    "report-frames-string": ("report.json", json.dumps({"frames": "5"}), ["'frames'"]),
    "report-frames-missing": ("report.json", json.dumps({"scenario": SCENARIO}),
                              ["'frames'", "missing"]),
    "report-not-json": ("report.json", "{frames: 3", ["not valid JSON"]),
    "report-list": ("report.json", "[3]", ["JSON object"]),
    "report-frames-bool": ("report.json", json.dumps({"frames": True}), ["'frames'"]),
    "report-frames-zero": ("report.json", json.dumps({"frames": 0}), ["'frames'"]),
    "report-not-utf8": ("report.json", b'{"frames": 3, "x": "\xff"}', ["not UTF-8"]),
    "det-past-report": ("det.txt", "9,-1,1,1,4,4,0.9,1,-1,-1\n", ["frame 9", "past"]),
    "det-width-negative": ("det.txt", "1,-1,1,1,-4,4,0.9,1,-1,-1\n", ["'w' (column 5)"]),
    "scenario-bomb": ("scenario.yaml", _bomb(), ["alias"]),
}


@pytest.mark.parametrize("case", sorted(REPLAY_CASES))
def test_bad_replay_folders_are_refused(tmp_path, capsys, case):
    name, text, words = REPLAY_CASES[case]
    run = _run_folder(tmp_path)
    (run / name).write_bytes(text if isinstance(text, bytes) else text.encode())
    t0 = time.perf_counter()
    code = main(["run", "scenario", SCENARIO, "--replay", str(run), "--out",
                 str(tmp_path / "out"), "--quiet"])
    assert time.perf_counter() - t0 < 5.0
    refused(capsys, code, name, *words)


# ---------------------------------------------------------------- pem fit run folders
FIT_CASES: dict[str, tuple[str, Callable[[Path], None], list[str]]] = {
    "gt-visibility-text": ("gt.jsonl", lambda d: (d / "gt.jsonl").write_text(
        _jsonl(_gt_record(visibility="high"))), ["'visibility'"]),
    "gt-missing-distance": ("gt.jsonl", lambda d: (d / "gt.jsonl").write_text(
        _jsonl({k: v for k, v in _gt_record().items() if k != "distance"})), ["'distance'"]),
    "det-text": ("det.txt", lambda d: (d / "det.txt").write_text("1,-1,x,1,1,1,0.9\n"),
                 ["'x' (column 3)"]),
    "tracks-duplicate": ("tracks.txt", lambda d: (d / "tracks.txt").write_text(
        TRK_ROW + "\n" + TRK_ROW + "\n"), ["occurs twice"]),
    "tracks-id-fraction": ("tracks.txt", lambda d: (d / "tracks.txt").write_text(
        _row(TRK_ROW, 1, "7.5") + "\n"), ["'id' (column 2)"]),
    "scenario-rate": ("scenario.yaml", lambda d: (d / "scenario.yaml").write_text(
        "camera:\n  rate: fast\n"), ["camera.rate"]),
    "tracks-missing": ("tracks.txt", lambda d: (d / "tracks.txt").unlink(), ["lacks"]),
    "report-frames": ("report.json", lambda d: (d / "report.json").write_text(
        '{"frames": "x"}'), ["'frames'"]),
}


@pytest.mark.parametrize("case", sorted(FIT_CASES))
def test_bad_pem_fit_folders_are_refused(tmp_path, capsys, case):
    name, spoil, words = FIT_CASES[case]
    run = _run_folder(tmp_path)
    spoil(run)
    code = main(["pem", "fit", str(run), "--out", str(tmp_path / "pem.json")])
    refused(capsys, code, name, *words)
    assert not (tmp_path / "pem.json").exists()


def test_pem_fit_of_a_good_hand_made_folder_loads_back(tmp_path, capsys):
    run = _run_folder(tmp_path, frames=6)
    assert main(["pem", "fit", str(run), "--out", str(tmp_path / "pem.json")]) == 0
    assert json.loads((tmp_path / "pem.json").read_text())["fitted_from"]["frames"] == 6


# ---------------------------------------------------------------- pem.json
def _pem(change: Callable[[dict], None]) -> dict:
    """The version 1 model (``pem.json``, beside the default) with ``change`` made."""
    data = json.loads(DEFAULT_FILE.with_name("pem.json").read_text(encoding="utf-8"))
    change(data)
    return data


def _set(dotted: str, value) -> Callable[[dict], None]:
    def change(data: dict) -> None:
        *parents, last = dotted.split(".")
        node = data
        for key in parents:
            node = node[key]
        node[last] = value

    return change


PEM_CASES: dict[str, tuple[object, list[str]]] = {
    "loss-string": (_set("tracking.loss_per_frame", "0.1"), ["tracking.loss_per_frame"]),
    "range-edge-string": (_set("bins.range_m", ["a", 1.0]), ["bins.range_m[0]"]),
    "delay-counts-zero": (lambda d: d["tracking"]["confirmation_delay_frames"].update(
        values=[1, 2], counts=[0, 0]), ["confirmation_delay_frames.counts", "sum to 0"]),
    "delay-counts-negative": (lambda d: d["tracking"]["confirmation_delay_frames"].update(
        values=[1, 2], counts=[3, -1]), ["confirmation_delay_frames.counts[1]"]),
    "delay-values-fraction": (lambda d: d["tracking"]["confirmation_delay_frames"].update(
        values=[1.5], counts=[3]), ["confirmation_delay_frames.values[0]"]),
    "coast-two": (_set("tracking.coast_prob", 2), ["tracking.coast_prob"]),
    "rho-too-big": (_set("box_noise.rho", [1.5, 0, 0, 0]), ["box_noise.rho[0]"]),
    "std-negative": (_set("box_noise.std", [0.1, -1, 0, 0]), ["box_noise.std[1]"]),
    "mean-three": (_set("box_noise.mean", [0, 0, 0]), ["box_noise.mean", "4 numbers"]),
    "min-trials-zero": (_set("detection.min_trials", 0), ["detection.min_trials"]),
    "cell-trials-string": (lambda d: d["detection"]["cells"][0].update(trials="5"),
                           ["detection.cells[0]"]),
    "cell-hits-over-trials": (lambda d: d["detection"]["cells"][0].update(trials=1, hits=2),
                              ["detection.cells[0]", "out of range"]),
    "false-boxes-short": (_set("false_tracks.boxes", [[1, 2]]), ["false_tracks.boxes"]),
    "false-durations-zero": (_set("false_tracks.duration_frames", [0]),
                             ["false_tracks.duration_frames[0]"]),
    "per-minute-nan": (_set("false_tracks.per_minute", float("nan")),
                       ["false_tracks.per_minute"]),
    "fitted-from-missing": (lambda d: d.pop("fitted_from"), ["fitted_from"]),
    "max-age-fraction": (_set("tracking.max_age_frames", 2.5), ["tracking.max_age_frames"]),
    "tracked-lengths": (lambda d: d["tracked"].update(hits=[1]), ["tracked.hits"]),
    "top-level-list": (lambda d: None, ["format"]),
    "not-json": ("{format: pem", ["not JSON"]),
    "not-utf8": (b'{"format": "paddysim-pem", "x": "\xff"}', ["not UTF-8"]),
    "deep-json": ("[" * 100000 + "]" * 100000, ["not JSON"]),
    "version-two": (_set("version", 2), ["version"]),
}


def _write_pem(path: Path, case: str) -> None:
    spec = PEM_CASES[case][0]
    if isinstance(spec, bytes):
        path.write_bytes(spec)
    elif isinstance(spec, str):
        path.write_text(spec)
    elif case == "top-level-list":
        path.write_text("[1, 2]")
    else:
        path.write_text(json.dumps(_pem(spec)))


@pytest.mark.parametrize("case", sorted(PEM_CASES))
def test_bad_pem_files_are_refused_by_report(tmp_path, capsys, case):
    path = tmp_path / f"pem-{case}.json"
    _write_pem(path, case)
    code = main(["pem", "report", str(path), "--out", str(tmp_path / "curves.png")])
    refused(capsys, code, path.name, *PEM_CASES[case][1])
    assert not (tmp_path / "curves.png").exists()


@pytest.mark.parametrize("case", ["delay-counts-zero", "rho-too-big", "loss-string"])
def test_bad_pem_files_are_refused_by_validate_before_any_episode(tmp_path, capsys, case):
    path = tmp_path / f"pem-{case}.json"
    _write_pem(path, case)
    t0 = time.perf_counter()
    code = main(["pem", "validate", "--model", str(path), "--policies", "always_go",
                 "--scenarios", SCENARIO, "--episodes", "1", "--quiet"])
    assert time.perf_counter() - t0 < 5.0
    refused(capsys, code, path.name, *PEM_CASES[case][1])


# ---------------------------------------------------------------- policy.zip
class _Payload:
    """Pickles as a call that would make a folder (it must never run)."""

    marker = ""

    def __reduce__(self):
        return os.mkdir, (self.marker,)


def _torch_bytes(obj) -> bytes:
    import torch

    buf = io.BytesIO()
    torch.save(obj, buf)
    return buf.getvalue()


META = {"algo": "ppo", "net_arch": [64, 64], "obs": "ground_truth", "config": {},
        "obs_scaling": "none"}


def _zip(path: Path, members: dict[str, bytes]) -> None:
    with zipfile.ZipFile(path, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)


def _policy(meta: dict | bytes | None = None, state: bytes | None = None, **drop) -> dict:
    members = {"paddysim.json": meta if isinstance(meta, bytes) else
               json.dumps(META if meta is None else meta).encode(),
               "policy.pth": state if state is not None else b"later"}
    for name in drop:
        members.pop(name.replace("_", "."), None)
    return members


POLICY_CASES: dict[str, tuple[object, list[str]]] = {
    "payload-pickle": ("payload", ["policy.pth", "nothing was run"]),
    "not-a-zip": (b"PK\x03\x04 not really a zip", ["not a zip file"]),
    "no-meta": (_policy(paddysim_json=True), ["paddysim.json"]),
    "no-state": (_policy(policy_pth=True), ["policy.pth"]),
    "meta-not-json": (_policy(b"{algo: ppo"), ["paddysim.json", "not JSON"]),
    "meta-list": (_policy(b"[1, 2]"), ["paddysim.json", "not an object"]),
    "meta-no-algo": (_policy({k: v for k, v in META.items() if k != "algo"}),
                     ["lacks field algo"]),
    "meta-algo-dqn": (_policy({**META, "algo": "dqn"}), ["field algo"]),
    "meta-net-arch": (_policy({**META, "net_arch": "big"}), ["field net_arch"]),
    "meta-net-arch-zero": (_policy({**META, "net_arch": [64, 0]}), ["field net_arch"]),
    "meta-obs": (_policy({**META, "obs": "sonar"}), ["field obs"]),
    "meta-scaling": (_policy({**META, "obs_scaling": "weird"}), ["field obs_scaling"]),
    "meta-config": (_policy({**META, "config": [1]}), ["field config"]),
    "meta-not-utf8": (_policy(b'{"algo": "\xff"}'), ["paddysim.json", "not JSON"]),
    "state-garbage": ("garbage", ["policy.pth"]),
    "state-list": ("list", ["policy.pth", "mapping of names to tensors"]),
}


def _write_policy(path: Path, case: str, tmp_path: Path) -> Path:
    spec = POLICY_CASES[case][0]
    marker = tmp_path / "payload-ran"
    if spec == "payload":
        _Payload.marker = str(marker)
        _zip(path, _policy(state=_torch_bytes({"w": _Payload()})))
    elif spec == "garbage":
        _zip(path, _policy(state=b"\x00\x01 not torch"))
    elif spec == "list":
        import torch

        _zip(path, _policy(state=_torch_bytes([torch.zeros(2)])))
    elif isinstance(spec, bytes):
        path.write_bytes(spec)
    else:
        _zip(path, spec)
    return marker


@pytest.mark.parametrize("case", sorted(POLICY_CASES))
def test_bad_policy_zips_are_refused_by_eval_policy(tmp_path, capsys, case):
    path = tmp_path / f"{case}.zip"
    marker = _write_policy(path, case, tmp_path)
    code = main(["eval-policy", str(path), "--scenario", SCENARIO, "--episodes", "1",
                 "--quiet"])
    refused(capsys, code, path.name, *POLICY_CASES[case][1])
    assert not marker.exists()


@pytest.mark.parametrize("case", ["payload-pickle", "meta-obs"])
def test_bad_policy_zips_are_refused_by_pem_validate(tmp_path, capsys, case):
    path = tmp_path / f"{case}.zip"
    marker = _write_policy(path, case, tmp_path)
    code = main(["pem", "validate", "--policies", str(path), "--scenarios", SCENARIO,
                 "--episodes", "1", "--quiet"])
    refused(capsys, code, path.name, *POLICY_CASES[case][1])
    assert not marker.exists()


# ---------------------------------------------------------------- ONNX detectors
def _onnx_model(path: Path, inputs: list[tuple[str, int, list]], output_shape: list,
                op: str = "Identity") -> None:
    onnx = pytest.importorskip("onnx")
    from onnx import helper

    ins = [helper.make_tensor_value_info(n, t, s) for n, t, s in inputs]
    out = helper.make_tensor_value_info("y", inputs[0][1], output_shape)
    node = helper.make_node(op, [inputs[0][0]], ["y"])
    graph = helper.make_graph([node], "g", ins, [out])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    onnx.save(model, str(path))


def _onnx_case(case: str, path: Path) -> None:
    from onnx import TensorProto

    f, i64 = TensorProto.FLOAT, TensorProto.INT64
    if case == "garbage":
        path.write_bytes(b"\x08\x01 not a protobuf model at all")
    elif case == "two-inputs":
        _onnx_model(path, [("x", f, [1, 3, 64, 64]), ("z", f, [1])], [1, 3, 64, 64])
    elif case == "int-input":
        _onnx_model(path, [("x", i64, [1, 3, 64, 64])], [1, 3, 64, 64])
    elif case == "three-d-input":
        _onnx_model(path, [("x", f, [3, 64, 64])], [3, 64, 64])
    elif case == "side-not-32":
        _onnx_model(path, [("x", f, [1, 3, 50, 50])], [1, 3, 50, 50])
    elif case == "output-layout":
        _onnx_model(path, [("x", f, [1, 3, 64, 64])], [1, 3, 64, 64])
    elif case == "dynamic-no-size":
        _onnx_model(path, [("x", f, [1, 3, "h", "w"])], [1, 3, "h", "w"])


ONNX_CASES = {"missing": ["no such file"], "garbage": ["onnxruntime can load"],
              "two-inputs": ["2 inputs"], "int-input": ["not a float"],
              "three-d-input": ["not a float"], "side-not-32": ["multiple of 32"],
              "output-layout": ["output"], "dynamic-no-size": ["input_size"]}


@pytest.mark.parametrize("case", sorted(ONNX_CASES))
def test_bad_onnx_detectors_are_refused(tmp_path, capsys, case):
    pytest.importorskip("onnxruntime")
    path = tmp_path / f"{case}.onnx"
    if case != "missing":
        pytest.importorskip("onnx")
        _onnx_case(case, path)
    code = main(["run", "scenario", SCENARIO, "--detector", f"onnx:{path}", "--no-overlap",
                 "--out", str(tmp_path / "out"), "--quiet"])
    refused(capsys, code, path.name, *ONNX_CASES[case])
