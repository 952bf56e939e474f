"""The two command lines start light: building their parsers imports none of the heavy
modules (those load only where a command runs them), ``import paddysim`` still registers
the gymnasium env whichever of the two is imported first, and ``paddysim bench startup``
reports the median of each command's runs."""

from __future__ import annotations

import argparse
import itertools
import json
import subprocess
import sys

from paddysim.bench import startup
from paddysim.cli import main as paddysim_main

HEAVY = ("torch", "pybullet", "cv2", "scipy", "matplotlib", "onnxruntime", "gymnasium")


def test_parsers_import_no_heavy_module_and_the_env_still_registers():
    code = ("import sys, paddysim.cli, perception.cli\n"
            "paddysim.cli.build_parser(); perception.cli.build_parser()\n"
            f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules) or '-')\n"
            "import gymnasium\n"
            "print(gymnasium.spec('paddysim/PaddyAvoid-v0').entry_point)\n"
            "print('torch' in sys.modules, 'pybullet' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split("\n")
    assert out[0] == "-", f"building the parsers imported: {out[0]}"
    assert out[1] == "paddysim.envs.paddy_avoid:PaddyAvoidEnv"
    assert out[2] == "False False"  # registering the id loads neither


def test_bench_startup_is_a_bench_kind(capsys):
    assert paddysim_main(["bench", "startup", "--repeats", "-1"]) == 2
    assert "argument --repeats: expected a positive number, got '-1'" in capsys.readouterr().err


def test_measure_takes_the_median_and_checks_the_exit_code():
    now = [0.0]
    lasting = itertools.cycle((0.001, 0.005, 0.003))  # s: each run's length, in turn
    codes = {"--frames": 2}

    def run(argv) -> int:
        now[0] += next(lasting)
        return next((c for flag, c in codes.items() if flag in argv), 0)

    got = startup.measure(3, run=run, clock=lambda: now[0])
    assert list(got) == ["python -c pass", *(label for label, *_ in startup.COMMANDS)]
    for label, *_ in startup.COMMANDS:  # the warm-up shifts which run is which: same set
        row = got[label]
        assert sorted((row["min_ms"], row["median_ms"], row["max_ms"])) == [1.0, 3.0, 5.0]
        assert row["met"] is True and row["exit_code"] == row["expected_exit_code"]
    codes["--frames"] = 1  # a bad flag that is not refused with 2 misses the goal
    assert not startup.measure(1, run=run, clock=lambda: now[0])[
        "paddysim run scenario x --frames -1"]["met"]


def test_script_falls_back_to_the_module(monkeypatch, tmp_path):
    monkeypatch.setattr(sys, "executable", str(tmp_path / "python"))
    assert startup.script("paddysim") == [str(tmp_path / "python"), "-m", "paddysim.cli"]


def test_bench_json_shape(monkeypatch, capsys, tmp_path):
    monkeypatch.setattr(startup, "measure", lambda repeats: {
        "python -c pass": {"median_ms": 30.0, "min_ms": 30.0, "max_ms": 30.0},
        "paddysim --help": {"median_ms": 120.0, "min_ms": 1.0, "max_ms": 2.0, "exit_code": 0,
                            "expected_exit_code": 0, "met": True}})
    monkeypatch.setattr(startup, "heavy_imported", lambda: [])
    out = tmp_path / "startup.json"
    assert startup.main(argparse.Namespace(repeats=2, json_out=str(out))) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads(out.read_text())
    assert printed["benchmark"] == "startup" and printed["repeats"] == 2
    assert printed["goal"] == {"median_ms_at_most": 300.0, "met": True}
