"""Numeric flags of both command lines: a count, seed, share or rate out of its range (or
not a number, NaN, inf) is refused by the parser — exit 2, the flag named, no traceback —
before the command does any work."""

from __future__ import annotations

import pytest

from paddysim.cli import main as paddysim_main
from perception.cli import main as perception_main

CASES = [
    (paddysim_main, ["dataset", "--images", "0", "--out", "OUT"], "--images"),
    (paddysim_main, ["dataset", "--images", "-5", "--out", "OUT"], "--images"),
    (paddysim_main, ["dataset", "--images", "2.5", "--out", "OUT"], "--images"),
    (paddysim_main, ["dataset", "--images", "4", "--seed", "-1", "--out", "OUT"], "--seed"),
    (paddysim_main, ["dataset", "--images", "4", "--workers", "0", "--out", "OUT"], "--workers"),
    (paddysim_main, ["dataset", "--images", "4", "--frames-per-episode", "nan", "--out", "OUT"],
     "--frames-per-episode"),
    (paddysim_main, ["run", "scenario", "crossing_farmer", "--seed", "-3", "--out", "OUT"],
     "--seed"),
    (paddysim_main, ["run", "scenario", "crossing_farmer", "--seed", "1e3", "--out", "OUT"],
     "--seed"),
    (paddysim_main, ["eval-policy", "stop_if_in_path", "--scenario", "head_on_approach",
                     "--seed", "x"], "--seed"),
    (paddysim_main, ["pem", "validate", "--tolerance", "2"], "--tolerance"),
    (paddysim_main, ["pem", "validate", "--tolerance", "nan"], "--tolerance"),
    (paddysim_main, ["pem", "validate", "--episodes", "0"], "--episodes"),
    (paddysim_main, ["pem", "validate", "--seed", "-2"], "--seed"),
    (paddysim_main, ["pem", "fit", "RUN", "--out", "OUT", "--match-iou", "1.5"], "--match-iou"),
    (paddysim_main, ["pem", "visibility-check", "--json", "OUT", "--steps", "0"], "--steps"),
    (paddysim_main, ["pem", "visibility-check", "--json", "OUT", "--speed", "nan"], "--speed"),
    (paddysim_main, ["train-policy", "--lr", "nan", "--out", "OUT"], "--lr"),
    (paddysim_main, ["train-policy", "--lr", "-1e-3", "--out", "OUT"], "--lr"),
    (paddysim_main, ["train-policy", "--steps", "0", "--out", "OUT"], "--steps"),
    (paddysim_main, ["train-policy", "--envs-per-scenario", "inf", "--out", "OUT"],
     "--envs-per-scenario"),
    (paddysim_main, ["label-audit", "--images", "0"], "--images"),
    (paddysim_main, ["detector-misses", "--weights", "W", "--data", "D", "--conf", "2"],
     "--conf"),
    (paddysim_main, ["bench", "sim", "--repeats", "0"], "--repeats"),
    (paddysim_main, ["benchmark", "--rate", "nan", "--out", "OUT"], "--rate"),
    (paddysim_main, ["benchmark", "--latency", "inf", "--out", "OUT"], "--latency"),
    (paddysim_main, ["benchmark", "--latency", "-5", "--out", "OUT"], "--latency"),
    (paddysim_main, ["benchmark", "--range-tolerance", "-1", "--out", "OUT"],
     "--range-tolerance"),
    (paddysim_main, ["benchmark", "--workers", "0", "--out", "OUT"], "--workers"),
    (perception_main, ["track-video", "V", "--conf-threshold", "-0.1", "--out", "OUT"],
     "--conf-threshold"),
    (perception_main, ["track-video", "V", "--min-confidence", "inf", "--out", "OUT"],
     "--min-confidence"),
    (perception_main, ["track-video", "V", "--threads", "0", "--out", "OUT"], "--threads"),
    (perception_main, ["evaluate", "--weights", "W", "--data", "D", "--conf-threshold", "1.5"],
     "--conf-threshold"),
    (perception_main, ["evaluate", "--weights", "W", "--data", "D", "--max-images", "0"],
     "--max-images"),
    (perception_main, ["evaluate", "--weights", "W", "--data", "D", "--box-merge", "-1"],
     "--box-merge"),
    (perception_main, ["evaluate-encoder", "--crops", "C", "--threads", "-1"], "--threads"),
    (perception_main, ["evaluate-encoder", "--crops", "C", "--min-gap", "-1"], "--min-gap"),
]


@pytest.mark.parametrize("main, argv, flag", CASES,
                         ids=[" ".join(argv[:1] + [flag]) + f"-{i}"
                              for i, (_, argv, flag) in enumerate(CASES)])
def test_a_numeric_flag_out_of_range_is_refused_by_the_parser(tmp_path, capsys, main, argv,
                                                             flag):
    out = tmp_path / "out"
    argv = [str(out) if a == "OUT" else a for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and f"argument {flag}" in err, err
    assert not out.exists()
