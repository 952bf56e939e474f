"""``paddysim bench startup``: how long the two command lines take to start.

Each command below runs as a fresh process of the installed console script (``paddysim``,
``perception`` beside the running interpreter; ``python -m paddysim.cli`` /
``python -m perception.cli`` where none is installed), output discarded, ``--repeats``
times (default 5) after one untimed warm-up; the figure is the median wall time in ms,
from the start of the process to its exit. ``python -c pass`` is timed the same way as the
interpreter's own floor. Goal: every command <= 300 ms, with none of the heavy modules
(``HEAVY``) imported by building the two parsers (``heavy_imported`` lists any that are).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from paddysim.bench.common import emit, machine

GOAL_MS = 300.0
#: (label, console script, arguments, the exit code it must give)
COMMANDS: tuple[tuple[str, str, tuple[str, ...], int], ...] = (
    ("paddysim --help", "paddysim", ("--help",), 0),
    ("paddysim score --help", "paddysim", ("score", "--help"), 0),
    ("paddysim run --help", "paddysim", ("run", "--help"), 0),
    ("paddysim run scenario x --frames -1", "paddysim", ("run", "scenario", "x", "--frames",
                                                         "-1"), 2),
    ("perception --help", "perception", ("--help",), 0),
    ("perception track --help", "perception", ("track", "--help"), 0),
)
#: Modules that building the parsers must not import.
HEAVY = ("torch", "pybullet", "cv2", "scipy", "matplotlib", "gymnasium", "onnxruntime")
_PROBE = ("import sys, paddysim.cli, perception.cli; paddysim.cli.build_parser(); "
          "perception.cli.build_parser(); "
          f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules))")

Runner = Callable[[Sequence[str]], int]


def script(name: str) -> list[str]:
    """The argv that starts console script ``name``: the installed one beside the running
    interpreter, else ``python -m <name>.cli``."""
    path = Path(sys.executable).parent / name
    if path.is_file() and os.access(path, os.X_OK):
        return [str(path)]
    return [sys.executable, "-m", f"{name}.cli"]


def run_quiet(argv: Sequence[str]) -> int:
    """Run ``argv`` with its output discarded; its exit code."""
    return subprocess.run(list(argv), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                          check=False).returncode


def time_command(argv: Sequence[str], repeats: int, run: Runner = run_quiet,
                 clock: Callable[[], float] = time.perf_counter) -> tuple[list[float], int]:
    """Wall times in ms of ``repeats`` runs of ``argv`` (after one untimed warm-up) and the
    exit code of the last run."""
    code = run(argv)
    times = []
    for _ in range(repeats):
        t0 = clock()
        code = run(argv)
        times.append((clock() - t0) * 1000.0)
    return times, code


def measure(repeats: int, run: Runner = run_quiet,
            clock: Callable[[], float] = time.perf_counter) -> dict:
    """``{label: {"median_ms", "min_ms", "max_ms", "exit_code", "expected_exit_code",
    "met"}}`` for every entry of :data:`COMMANDS`, plus ``python -c pass``."""
    out = {}
    floor, _ = time_command([sys.executable, "-c", "pass"], repeats, run, clock)
    out["python -c pass"] = {"median_ms": round(statistics.median(floor), 1),
                             "min_ms": round(min(floor), 1), "max_ms": round(max(floor), 1)}
    for label, name, tail, expected in COMMANDS:
        times, code = time_command([*script(name), *tail], repeats, run, clock)
        median = statistics.median(times)
        out[label] = {"median_ms": round(median, 1), "min_ms": round(min(times), 1),
                      "max_ms": round(max(times), 1), "exit_code": code,
                      "expected_exit_code": expected,
                      "met": code == expected and median <= GOAL_MS}
    return out


def heavy_imported() -> list[str]:
    """The :data:`HEAVY` modules in ``sys.modules`` of a fresh interpreter after it has
    built both parsers (empty: as it should be)."""
    done = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True,
                          check=True)
    return done.stdout.split()


def main(args: argparse.Namespace) -> int:
    repeats = args.repeats or 5
    if repeats < 1:
        from perception.errors import InputError

        raise InputError(f"--repeats {repeats}: expected 1 or more runs per command")
    commands = measure(repeats)
    heavy = heavy_imported()
    timed = [v for k, v in commands.items() if "met" in v]
    result = {
        "benchmark": "startup",
        "repeats": repeats,
        "commands": commands,
        "heavy_imported": heavy,
        "goal": {"median_ms_at_most": GOAL_MS,
                 "met": all(v["met"] for v in timed) and not heavy},
        "machine": machine(),
    }
    return emit(result, args.json_out)
