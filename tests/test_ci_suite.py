"""The project's own CI gate: the `ci`-tagged scenarios with the shipped weights must meet
the expectations in their files, so that a perception regression fails the build."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from paddysim.loop import pipeline


@pytest.mark.slow
def test_ci_suite_meets_every_expectation(tmp_path):
    if not pipeline.DEFAULT_WEIGHTS.is_file():
        pytest.fail(f"{pipeline.DEFAULT_WEIGHTS} is missing: the shipped weights must be in git")
    junit = tmp_path / "junit.xml"
    proc = subprocess.run([sys.executable, "-m", "paddysim.cli", "suite", "--tag", "ci",
                           "--out", str(tmp_path / "suite"), "--junit", str(junit), "--quiet"],
                          capture_output=True, text=True, timeout=1800)
    print(proc.stdout)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = json.loads((tmp_path / "suite" / "summary.json").read_text())
    assert summary["passed"] and len(summary["scenarios"]) >= 5
    assert "failures=\"0\"" in junit.read_text()
