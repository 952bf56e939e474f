"""One run of a sweep, in a worker: build the perception from the spec's settings, run the
closed loop, and return the row for results.csv. :func:`run_one` never raises: a failing
run comes back as a row with ``status`` ``failed`` and its error, so the sweep goes on.

Threads are pinned to one per worker (the runs themselves are the parallelism; thread
pools fight on few cores): the local backend starts each run as a fresh process,
``python -m paddysim.sweep.worker``, with ``OMP_NUM_THREADS`` / ``OPENBLAS_NUM_THREADS`` /
``MKL_NUM_THREADS`` set to 1 before numpy loads and the software renderer kept to the
worker's own thread (:func:`worker_env`); the spec arrives as
JSON on stdin and the row leaves as JSON on stdout, while everything the libraries print
goes to stderr. Ray tasks call :func:`run_one` directly, in Ray worker processes started
with the same variables (:class:`~paddysim.sweep.backends.RayBackend`).
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
import traceback
from pathlib import Path

from paddysim.sweep.grid import RunSpec, sweep_config

# one thread per pool in a worker; LP_NUM_THREADS=0: Mesa's llvmpipe (the EGL renderer on
# a CPU) rasterises in the calling thread instead of one helper thread per core
THREAD_VARIABLES = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                    "MKL_NUM_THREADS": "1", "NUMEXPR_NUM_THREADS": "1",
                    "VECLIB_MAXIMUM_THREADS": "1", "LP_NUM_THREADS": "0"}
ERROR_CHARS = 600  # the error column holds this much; the full traceback is in error.txt
_PINNED: list = []


def worker_env(base: dict | None = None) -> dict[str, str]:
    """The environment of a worker process: ``base`` (default os.environ) with one thread
    per BLAS/OpenMP pool and this package importable."""
    env = dict(os.environ if base is None else base)
    env.update(THREAD_VARIABLES)
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    return env


def pin_threads() -> None:
    """One thread for BLAS (threadpoolctl) and torch, when they are loaded."""
    os.environ.update(THREAD_VARIABLES)
    try:
        from threadpoolctl import threadpool_limits

        _PINNED[:] = [threadpool_limits(limits=1)]  # held: the limits stay in force
    except ImportError:  # pragma: no cover - a dependency
        pass
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(1)


def base_row(spec: RunSpec) -> dict:
    """The columns a row has whatever happened: key, scenario, seed, settings."""
    return {"run_key": spec.key, "scenario": spec.scenario, "seed": spec.seed,
            **spec.labels, **{k: v for k, v in spec.settings.items()}}


def failed_row(spec: RunSpec, error: str, wall_s: float = 0.0) -> dict:
    """The row of a run that did not finish."""
    text = " ".join(str(error).split())
    return {**base_row(spec), "status": "failed", "error": text[:ERROR_CHARS],
            "wall_s": round(wall_s, 3)}


def report_row(spec: RunSpec, report: dict, wall_s: float) -> dict:
    """The row of a finished run: the report's key figures flattened (see results.py)."""
    from paddysim.sweep.results import figures_from_report

    return {**base_row(spec), **figures_from_report(report), "status": "ok", "error": "",
            "wall_s": round(wall_s, 3)}


def _scenario(spec: RunSpec):
    from paddysim.scenario import Scenario, load_scenario

    if spec.scenario_data is not None:
        return Scenario(Path(spec.scenario_source or spec.scenario).stem,
                        Path(spec.scenario_source or spec.scenario), spec.scenario_data)
    return load_scenario(spec.scenario).with_overrides(seed=spec.seed)


def run_one(spec: RunSpec | dict) -> dict:
    """Run one combination and return its row; never raises."""
    t0 = time.perf_counter()
    spec = RunSpec.from_json(spec) if isinstance(spec, dict) else spec
    run_dir = Path(spec.run_dir) if spec.run_dir else None
    try:
        pin_threads()
        from paddysim.loop import pipeline, runner

        options = runner.RunOptions(frames=spec.options.frames, video=spec.video,
                                    draw_gt=False, progress=False, plots=False,
                                    min_visibility=spec.options.min_visibility,
                                    min_height=spec.options.min_height)
        config = sweep_config(spec.settings)

        def execute(where) -> dict:
            if spec.replay:
                from paddysim.loop.replay import replay_run

                return replay_run(spec.replay, where, config, options, overwrite=True)
            scenario = _scenario(spec)
            perception = pipeline.build(config, scenario.seed)
            pin_threads()  # building may have loaded torch
            return runner.run(scenario, where, options, perception, overwrite=True)

        if run_dir is None:
            import tempfile

            with tempfile.TemporaryDirectory(prefix="paddysim-sweep-") as tmp:
                report = execute(tmp)
        else:
            report = execute(run_dir)
            if not (spec.keep_files or spec.video):
                _keep_only(run_dir, "report.json")
            (run_dir / "error.txt").unlink(missing_ok=True)
        return report_row(spec, report, time.perf_counter() - t0)
    except BaseException as err:  # noqa: BLE001 - a run's failure is data, not a crash
        if isinstance(err, KeyboardInterrupt):
            raise
        message = f"{type(err).__name__}: {err}"
        if run_dir is not None:
            try:
                run_dir.mkdir(parents=True, exist_ok=True)
                (run_dir / "error.txt").write_text(traceback.format_exc(), encoding="utf-8")
                if not (spec.keep_files or spec.video):
                    _keep_only(run_dir, "error.txt")
            except OSError:
                pass
        return failed_row(spec, message, time.perf_counter() - t0)


def _keep_only(run_dir: Path, name: str) -> None:
    """Remove everything in ``run_dir`` but ``name``."""
    for path in run_dir.iterdir():
        if path.name == name:
            continue
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)


def main() -> int:
    """``python -m paddysim.sweep.worker``: a spec on stdin, its row on stdout."""
    result = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(2, 1)  # whatever the libraries print (also from C) goes to stderr
    sys.stdout = sys.stderr
    spec = RunSpec.from_json(json.loads(sys.stdin.read()))
    row = run_one(spec)
    result.write(json.dumps(row, default=str) + "\n")
    result.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
