"""Scenario files: the shipped set validates; bad files give file/line/field errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from paddysim.scenario import available, load_scenario
from perception.errors import InputError

SHIPPED = ["crossing_farmer", "two_farmers_overlap", "buffalo_crossing", "farmer_postures",
           "farmer_leading_buffalo", "far_field", "head_on_approach", "empty_field"]


def test_every_required_scenario_ships_and_validates():
    names = available()
    for name in SHIPPED:
        assert name in names
        sc = load_scenario(name)
        assert sc.description and sc.duration > 0 and sc.data["camera"]["rate"] > 0


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, line, field, words", [
    ("seed: 1\nduration: 5\ncolour: red\n", 3, "colour", "unknown key"),
    ("seed: 1\nduration: five\n", 2, "duration", "expected a number"),
    ("actors:\n  - kind: dragon\n    start: [1, 2]\n", 2, "actors[0].kind", "not one of"),
    ("actors:\n  - kind: farmer\n    start: [1, 2]\n    script:\n      - walk_to: [3]\n",
     5, "actors[0].script[0].walk_to", "2 numbers"),
    ("camera:\n  width: 640\n  rate: -3\n", 3, "camera.rate", "below the minimum"),
    ("actors:\n  - kind: buffalo\n    start: [1, 2]\n    posture: squat\n", 4,
     "actors[0].posture", "not a buffalo posture"),
    ("actors:\n  - kind: buffalo\n    start: [1, 2]\n    looks:\n      sleeves: long\n", 5,
     "actors[0].looks.sleeves", "a buffalo's looks take hide, socks, horns"),
    ("actors:\n  - kind: farmer\n    start: [1, 2]\n    looks: {shirt: [0.2, 1.4, 0.1]}\n", 4,
     "actors[0].looks.shirt", "0..1"),
    ("actors:\n  - kind: farmer\n    start: [1, 2]\n    looks:\n      build: 2\n", 5,
     "actors[0].looks.build", "above the maximum"),
])
def test_schema_errors_name_file_line_and_field(tmp_path, text, line, field, words):
    path = _write(tmp_path, text)
    with pytest.raises(InputError) as err:
        load_scenario(str(path))
    message = str(err.value)
    assert str(path) in message
    assert f"line {line}" in message
    assert f"field {field}" in message
    assert words in message


def test_unknown_name_lists_the_shipped_scenarios():
    with pytest.raises(InputError) as err:
        load_scenario("crossing_farmr")
    assert "crossing_farmer" in str(err.value) and "empty_field" in str(err.value)


def test_cli_bad_scenario_exits_2_without_traceback(tmp_path):
    path = _write(tmp_path, "seed: 1\nactors:\n  - kind: farmer\n    start: [1, x]\n")
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "paddysim.cli", "run", "scenario", str(path),
                           "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "line 4" in proc.stderr and "actors[0].start" in proc.stderr
    assert not out.exists()


def test_cli_bad_flag_exits_2(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "paddysim.cli", "run", "scenario",
                           "crossing_farmer", "--size", "big"], capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and "--size" in proc.stderr


def test_looks_keys_change_only_what_they_name():
    from paddysim.world import buffalo, farmer

    base = farmer.FarmerLooks(1.7, (0.1, 0.2, 0.3), (0.4, 0.5, 0.6), (0.7, 0.6, 0.5), True)
    long = farmer.with_overrides(base, {"sleeves": "long", "rolled": False, "shirt": [0, 0, 1],
                                        "build": None})
    assert (long.sleeves, long.rolled, long.shirt, long.build) == ("long", False, (0, 0, 1), 1.0)
    colours = {p.name: p.rgba[:3] for p in farmer.build_parts(long)}
    assert colours["fore_l"] == (0, 0, 1)  # long sleeves: forearms in the shirt
    assert colours["shin_r"] == base.trousers  # unrolled: shins in the trousers
    plain = {p.name: p.rgba[:3] for p in farmer.build_parts(base)}
    assert plain["fore_l"] == plain["shin_l"] == base.skin  # the looks before the keys
    wide = farmer.build_parts(farmer.with_overrides(base, {"build": 1.1}))
    assert wide[1].size[0] == pytest.approx(farmer.build_parts(base)[1].size[0] * 1.1)
    herd = buffalo.with_overrides(buffalo.BuffaloLooks(1.4, (0.2, 0.2, 0.2)),
                                  {"socks": True, "horns": 1.2})
    parts = {p.name: p for p in buffalo.build_parts(herd)}
    assert parts["lower_fl"].rgba[:3] == buffalo.SOCKS_RGB
    assert parts["horn_l0"].size[1] == pytest.approx(0.13 * 1.2)
