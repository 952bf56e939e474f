"""`paddysim detection-area` end to end on tiny grids with the real renderer and stack, and
its refusals of bad input."""

from __future__ import annotations

import json

import pytest
from cli_checks import refused

from paddysim.cli import main

FILES = ("detection_area.json", "heatmap_buffalo_walking.png", "heatmap_farmer_standing.png")


def _tiny(out, *extra: str) -> list[str]:
    return ["detection-area", "--out", str(out), "--ahead", "4:7", "--lateral", "1",
            "--trials", "2", "--quiet", *extra]


@pytest.mark.slow
def test_oracle_map_is_complete_and_the_same_bytes_whatever_the_workers(tmp_path, capsys):
    args = ("--detector", "oracle", "--targets", "farmer_standing,buffalo_walking")
    assert main(_tiny(tmp_path / "a", "--workers", "1", *args)) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path / "a" / "detection_area.json")
    assert main(_tiny(tmp_path / "b", "--workers", "2", *args)) == 0
    for name in FILES:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    doc = json.loads((tmp_path / "a" / "detection_area.json").read_text())
    assert doc["grid"]["rows"] == 3 and doc["grid"]["columns"] == 2
    assert doc["counts"]["cells"] == 12 and doc["counts"]["trials"] == 24
    assert doc["counts"]["frames_with_overlapping_targets"] == 0
    for cell in doc["cells"]:
        # the oracle reports every visible actor, and deep SORT confirms it on frame 3
        assert cell["trials"] == 2 and cell["detected"] == 2 and cell["p"] == 1.0
        assert cell["wilson_lower"] == pytest.approx(2 / (2 + 1.959964 ** 2), abs=1e-4)
        assert cell["median_time_to_confirm_s"] == pytest.approx(0.2)
        assert cell["mean_iou"] == pytest.approx(1.0)
        assert 0.0 <= cell["mean_position_error_m"] < 1.0
    zones = {z["target"]: z for z in doc["zones"]["targets"]}
    assert zones["farmer_standing"]["confirmed_95"] == {"from_m": 4.0, "to_m": 7.0}
    assert zones["farmer_standing"]["stop_zone_cells"] == 0  # the grid starts at 4 m
    assert (tmp_path / "a" / "timing.json").is_file()
    page = (tmp_path / "a" / "report.html").read_text()  # its page, written with the map
    assert "farmer_standing" in page and "<table" in page and "http" not in page
    from paddysim.report import render

    # the two maps' pages differ only by the folder's name in the title
    assert render(tmp_path / "a", "map") == render(tmp_path / "b", "map")
    # a second run into the same folder needs --overwrite
    assert refused(capsys, main(_tiny(tmp_path / "a", *args)), "--overwrite")


@pytest.mark.slow
def test_shipped_stack_map_repeats_byte_for_byte(tmp_path, capsys):
    args = ("--targets", "farmer_standing", "--ahead", "5:8", "--workers", "2")
    for name in ("a", "b"):
        assert main(_tiny(tmp_path / name, *args)) == 0
    capsys.readouterr()
    for name in ("detection_area.json", "heatmap_farmer_standing.png"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    doc = json.loads((tmp_path / "a" / "detection_area.json").read_text())
    assert doc["settings"]["perception"]["detector"] == "yolo"
    assert doc["settings"]["perception_settings"]["detector"]["weights"].endswith(".pt")
    cells = doc["cells"]
    assert len(cells) == 6
    # a standing farmer 5-8 m ahead on the centre line is what the shipped detector sees best
    assert sum(c["detected"] for c in cells) >= 10
    assert all(c["mean_iou"] is None or c["mean_iou"] > 0.5 for c in cells)


@pytest.mark.parametrize("argv, words", [
    (["--targets", "farmer_standing,dog"], ("--targets", "dog", "farmer_walking")),
    (["--ahead", "5:5"], ("--ahead", "NEAR < FAR")),
    (["--lateral=3:-3"], ("--lateral", "RIGHT < LEFT")),
    (["--cell", "0.7"], ("whole number",)),
    (["--ahead", "0:500"], ("at most 100 m",)),
    (["--set", "tracker.max_age=-1"], ("tracker.max_age",)),
    (["--detector", "python:nowhere.py:make"], ("nowhere.py",)),
    (["--trials", "0"], ("--trials",)),
])
def test_bad_input_is_refused_before_any_work(tmp_path, capsys, argv, words):
    out = tmp_path / "out"
    assert refused(capsys, main(_tiny(out, *argv)), *words)
    assert not out.exists()


def test_flags_make_the_grid_and_the_stopping_zone():
    from paddysim.cli import build_parser
    from paddysim.commands.detection_area import _settings

    parse = build_parser().parse_args
    settings, zone = _settings(parse(["detection-area"]))
    assert settings.grid.shape == (30, 16) and settings.trials == 4
    assert [t.name for t in settings.targets][:2] == ["farmer_standing", "farmer_walking"]
    assert zone.length == pytest.approx(0.7 * 1.0 + 0.7 ** 2 / (2 * 0.5))  # 1.19 m
    _, zone = _settings(parse(["detection-area", "--speed", "1.0", "--reaction", "0.5",
                               "--decel", "1.0"]))
    assert zone.length == pytest.approx(1.0)
    settings, zone = _settings(parse(["detection-area", "--stop-zone", "6",
                                      "--lateral=-3:5", "--ahead", "2:12", "--cell", "0.5"]))
    assert zone.length == 6.0 and zone.to_json()["from"] == "--stop-zone"
    assert settings.grid.shape == (20, 16)
