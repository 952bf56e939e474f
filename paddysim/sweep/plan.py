"""A sweep's plan from its command-line inputs: every input checked (unknown scenario,
unknown ``--set`` key, bad seed range → InputError, before anything runs) and the grid
expanded into run specs that carry their validated scenario."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from paddysim.sweep.grid import (
    RunOptionsSpec,
    RunSpec,
    check_rows,
    check_setting_keys,
    combinations,
    expand,
    parse_seeds,
    parse_settings,
    run_key,
)
from perception.errors import InputError
from perception.metrics.score import MIN_HEIGHT, MIN_VISIBILITY


@dataclass
class SweepPlan:
    """The runs of one sweep and where they go."""

    out_dir: Path
    specs: list[RunSpec]
    setting_keys: list[str]


def split_names(text: str) -> list[str]:
    """``A,B`` → [A, B] (blanks dropped, order kept, duplicates once)."""
    return list(dict.fromkeys(n.strip() for n in str(text).split(",") if n.strip()))


def make_plan(scenarios: Sequence[str], out_dir: str | os.PathLike, seeds: str | None = None,
              settings: Sequence[str] = (), frames: int | None = None,
              min_visibility: float = MIN_VISIBILITY, min_height: float = MIN_HEIGHT,
              video: bool = False, keep_files: bool = False,
              replay: Sequence[str] = ()) -> SweepPlan:
    """Check the inputs and expand the grid. ``seeds`` None: each scenario's own seed.
    ``replay``: recorded run folders instead of scenarios (tracker settings only)."""
    from paddysim.scenario import load_scenario

    if replay:
        if scenarios or seeds is not None:
            raise InputError("--replay: give recorded run folders instead of --scenarios and "
                             "--seeds (a replay keeps the run's scenario and seed)")
        return _replay_plan(replay, out_dir, settings, frames, min_visibility, min_height,
                            keep_files)
    if not scenarios:
        raise InputError("--scenarios: give at least one scenario name or file")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a folder")
    if frames is not None and int(frames) < 1:
        raise InputError(f"--frames {frames}: must be 1 or more")
    seed_list = parse_seeds(seeds) if seeds is not None else None
    grid = parse_settings(settings)
    check_setting_keys(grid)
    check_rows(grid)
    loaded = {name: load_scenario(name) for name in scenarios}
    seeds_by = {name: seed_list if seed_list is not None else [sc.seed]
                for name, sc in loaded.items()}
    options = RunOptionsSpec(frames=int(frames) if frames is not None else None,
                             min_visibility=float(min_visibility), min_height=float(min_height))
    specs = expand(list(scenarios), seeds_by, grid, options)
    check_weights(specs)
    for spec in specs:
        scenario = loaded[spec.scenario].with_overrides(seed=spec.seed)
        spec.scenario_data = scenario.data
        spec.scenario_source = str(scenario.source)
        spec.run_dir = str((out / "runs" / spec.key).resolve())
        spec.video, spec.keep_files = video, keep_files or video
    return SweepPlan(out, specs, list(grid))


REPLAY_LABELS = ("replay", "recorded.detector.weights")


def recorded_runs(paths: Sequence[str], out_dir: Path) -> list[str]:
    """``paths`` with every folder that is not itself a recorded run (no report.json)
    replaced by the recorded runs under it: a suite's or a sweep's ``--keep-files`` output
    replays whole. Runs under ``out_dir`` (this sweep's own) are left out."""
    found: list[str] = []
    own = out_dir.resolve()
    for given in paths:
        path = Path(given)
        if not path.is_dir() or (path / "report.json").is_file():
            found.append(given)  # a run, or an error that RecordedRun words
            continue
        runs = sorted(p.parent for p in path.rglob("det.txt")
                      if (p.parent / "report.json").is_file()
                      and not p.parent.resolve().is_relative_to(own))
        if not runs:
            raise InputError(f"--replay {path}: neither a recorded run nor a folder holding "
                             "any (no det.txt beside a report.json under it)")
        found += [str(r) for r in runs]
    return found


def _replay_plan(dirs: Sequence[str], out_dir: str | os.PathLike, settings: Sequence[str],
                 frames: int | None, min_visibility: float, min_height: float,
                 keep_files: bool) -> SweepPlan:
    """One run per recorded folder × tracker-setting combination."""
    from paddysim.loop.replay import RecordedRun

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a folder")
    grid = parse_settings(settings)
    check_setting_keys(grid)
    for key in grid:
        if not key.startswith("tracker."):
            raise InputError(f"--set {key}: a replay sweeps tracker settings only "
                             "(tracker.…); the detections are the recorded ones")
    check_rows(grid)
    options = RunOptionsSpec(frames=int(frames) if frames is not None else None,
                             min_visibility=float(min_visibility), min_height=float(min_height))
    specs: dict[str, RunSpec] = {}
    for d in dict.fromkeys(recorded_runs(dirs, out)):
        run = RecordedRun(d)
        where = str(run.dir.resolve())
        # which recorded run, and the detector that recorded it: the columns that tell rows
        # of runs recorded with two detectors apart
        labels = {"replay": str(d), "recorded.detector.weights":
                  run.recorded_settings.get("detector", {}).get("weights") or ""}
        for combo in combinations(grid):
            key = run_key(f"{run.dir.name}-replay", run.scenario.seed,
                          {**combo, "replay": where}, options)
            specs.setdefault(key, RunSpec(
                key=key, scenario=run.scenario.name, seed=run.scenario.seed, settings=combo,
                options=options, run_dir=str((out / "runs" / key).resolve()),
                keep_files=keep_files, replay=where, labels=labels))
    return SweepPlan(out, list(specs.values()), [*REPLAY_LABELS, *grid])


def check_weights(specs: Sequence[RunSpec]) -> None:
    """InputError when a run would use the YOLO detector and its weights are missing (the
    one failure every such run would share, so it is caught before anything runs)."""
    from paddysim.loop import pipeline
    from paddysim.sweep.grid import sweep_config

    seen: set[str] = set()
    for spec in specs:
        det = sweep_config(spec.settings)["detector"]
        weights = str(det["weights"] or pipeline.DEFAULT_WEIGHTS)
        if det["kind"] != "yolo" or weights in seen:
            continue
        if not Path(weights).is_file():
            raise InputError(f"{weights}: no detector weights there (detector.kind=yolo is "
                             "the default); give --set detector.weights=FILE, run `make "
                             "models`, or use --set detector.kind=oracle")
        seen.add(weights)
