"""``paddysim bench sweep``: how a sweep scales from 1 to 2 workers on this machine, for
the local backend and (when Ray is importable) the Ray backend, and what each backend
costs per run on top of the run itself.

Each measurement runs the same short grid (``--repeats`` runs, default 8, of
crossing_farmer with seeds 0…, 20 frames, oracle detector, deep SORT with the histogram
encoder) into a temporary folder. Ray's local instance is started before the clock starts
(its start time is reported apart). Two throughputs, in runs per minute:

- ``runs_per_min``: the whole sweep, cold — every worker's first run included;
- ``steady_runs_per_min``: after each worker's first run, ``(runs - workers)`` results
  over the time from the ``workers``-th result to the last. This is the rate a long
  sweep runs at; a Ray worker's first task pays its process's imports and the first
  EGL context (about a second here), which a grid of a few 2-second runs cannot
  amortise but a real sweep (hundreds of runs) does.

``speedup_2_over_1`` is the steady ratio, the goal's figure; ``cold_speedup_2_over_1``
the whole-sweep ratio of this short grid.
Overhead per run, measured with 1 worker: wall time per run minus the time the worker
spent in the run itself (``wall_s``: scenario, perception build, closed loop) — process
start and imports for the local backend, those plus scheduling for Ray.
Goal: 2 workers over 1 worker >= 1.8x for both backends. ``busy_cores`` (from
/proc/stat) is how many cores the whole machine kept busy during a measurement: about
the worker count on an otherwise idle machine; more means other work competed with the
sweep, and the scaling figure then says more about the machine than about the sweep.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from paddysim.bench.common import emit, machine
from paddysim.sweep import LocalBackend, RayBackend, make_plan, run_sweep
from paddysim.sweep.backends import ray_available
from paddysim.sweep.results import read_rows

GOAL_SCALING = 1.8
SCENARIO = "crossing_farmer"
FRAMES = 20
SETTINGS = ("detector.kind=oracle", "tracker.kind=deepsort", "encoder.kind=histogram")


def _cpu_jiffies() -> tuple[int, int] | None:
    """(busy, total) jiffies of all cores since boot, None where /proc/stat is missing."""
    try:
        fields = [int(v) for v in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
    except (OSError, ValueError):
        return None
    idle = fields[3] + (fields[4] if len(fields) > 4 else 0)
    return sum(fields) - idle, sum(fields)


def measure(make_backend, workers: int, runs: int) -> dict:
    """One sweep of ``runs`` runs on ``make_backend(workers)``: throughput and overhead."""
    with tempfile.TemporaryDirectory(prefix="paddysim-bench-sweep-") as tmp:
        plan = make_plan([SCENARIO], tmp, seeds=f"0-{runs - 1}", settings=SETTINGS,
                         frames=FRAMES)
        backend = make_backend(workers)
        start_s = None
        if isinstance(backend, RayBackend):
            backend.start()
            start_s = backend.start_s
        timed = _Timed(backend)
        try:
            t0, cpu0 = time.perf_counter(), _cpu_jiffies()
            outcome = run_sweep(plan, timed, progress=False)
            wall, cpu1 = time.perf_counter() - t0, _cpu_jiffies()
        finally:
            if isinstance(backend, RayBackend):
                backend.stop()
        _, rows = read_rows(outcome.csv)
        in_run = sum(float(r["wall_s"]) for r in rows.values())
    result = {"workers": workers, "runs": runs, "failed": outcome.failed,
              "wall_s": round(wall, 2), "runs_per_min": round(60.0 * runs / wall, 2),
              "mean_run_s": round(in_run / max(1, len(rows)), 3),
              "overhead_per_run_s": round((wall * workers - in_run) / runs, 3)}
    done = timed.done_at
    if len(done) > workers and done[-1] > done[workers - 1]:
        result["steady_runs_per_min"] = round(
            60.0 * (len(done) - workers) / (done[-1] - done[workers - 1]), 2)
    if cpu0 and cpu1 and cpu1[1] > cpu0[1]:
        share = (cpu1[0] - cpu0[0]) / (cpu1[1] - cpu0[1])
        result["busy_cores"] = round(share * (os.cpu_count() or 1), 2)
    if start_s is not None:
        result["ray_start_s"] = round(start_s, 2)
    return result


class _Timed:
    """A backend proxy that notes when each result arrives (perf_counter seconds)."""

    def __init__(self, backend) -> None:
        self.backend = backend
        self.done_at: list[float] = []

    def run(self, specs):
        for row in self.backend.run(specs):
            self.done_at.append(time.perf_counter())
            yield row


def scaling(make_backend, runs: int) -> dict:
    one = measure(make_backend, 1, runs)
    two = measure(make_backend, 2, runs)
    cold = two["runs_per_min"] / one["runs_per_min"]
    steady = None
    if "steady_runs_per_min" in one and "steady_runs_per_min" in two:
        steady = two["steady_runs_per_min"] / one["steady_runs_per_min"]
    ratio = steady if steady is not None else cold
    return {"workers_1": one, "workers_2": two, "speedup_2_over_1": round(ratio, 3),
            "cold_speedup_2_over_1": round(cold, 3), "goal_met": ratio >= GOAL_SCALING}


def main(args: argparse.Namespace) -> int:
    runs = max(3, int(getattr(args, "repeats", None) or 8))
    load_before = machine()["load_average_1min"]
    result: dict = {"benchmark": "sweep",
                    "grid": {"scenario": SCENARIO, "runs": runs, "frames": FRAMES,
                             "settings": list(SETTINGS)},
                    "goal": {"speedup_2_over_1": GOAL_SCALING}}
    result["local"] = scaling(lambda w: LocalBackend(w), runs)
    if ray_available():
        result["ray"] = scaling(lambda w: RayBackend(w), runs)
        per_run = result["ray"]["workers_1"]["wall_s"] / runs
        local_per_run = result["local"]["workers_1"]["wall_s"] / runs
        result["ray_overhead_per_run_s"] = {
            "over_run": result["ray"]["workers_1"]["overhead_per_run_s"],
            "over_local_backend": round(per_run - local_per_run, 3)}
    else:
        result["ray"] = None
        result["ray_note"] = "ray is not importable here (pip install 'paddysim[ray]')"
    result["machine"] = {**machine(), "load_average_1min_before": load_before,
                         "cpu_count": os.cpu_count()}
    return emit(result, getattr(args, "json_out", None))
