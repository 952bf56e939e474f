"""``paddysim benchmark``: a versioned hazard suite — each case's episodes (the policy in
the loop, perception delivered late) on a backend, resumable, scored into benchmark.json,
summary.md and a Markdown table.

The output folder holds:

- ``benchmark_config.json``: what the episodes depend on (version, policy, obs, env and
  perception settings, latency); a rerun with the same ``--out`` must match it, so results
  of two configurations never mix;
- ``latency.json``: the latency actually applied (``--latency auto`` measures it once,
  before the episodes, and a rerun reuses it);
- ``episodes.jsonl``: one row per finished episode, appended (and flushed) as each one
  finishes; a rerun skips the ``ok`` ones and retries the failed ones;
- ``benchmark.json`` and ``summary.md``: rewritten at the end of every run (also an
  interrupted one) from every row so far.

Scoring: :mod:`paddysim.hazard.benchmark_score`; one episode:
:mod:`paddysim.hazard.benchmark_episode`; latency: :mod:`paddysim.envs.latency`.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from paddysim.hazard import benchmark_score as scoring
from paddysim.hazard.benchmark_cases import Case
from paddysim.hazard.benchmark_episode import EpisodeSpec
from paddysim.util.settings import differing_keys
from perception.errors import InputError
from perception.fileio import write_json_atomic, write_text_atomic
from perception.tables import markdown_table

EPISODES = "episodes.jsonl"
THUMBNAILS = "thumbnails"  # the critical moments' JPEGs, one per rendered episode
CALIBRATION_STEPS = 25  # env steps of the --latency auto measurement (the first 5 skipped)


@dataclass
class BenchmarkSetup:
    """What a benchmark run is: the cases, seeds, policy, observation mode, the checked
    env config, and the latency setting (``latency``: "auto" or milliseconds; ``rate_hz``
    None = every env step)."""

    version: str
    cases: list[Case]
    seeds: list[int]
    policy: str
    obs: str
    config: dict
    latency: str | float = "auto"
    rate_hz: float | None = None
    labels: dict = field(default_factory=dict)  # detector / tracker names, for the report

    def fingerprint(self) -> dict:
        """The part of the setup the episodes' results depend on (not the cases or seeds:
        a rerun may add some)."""
        out = {"version": self.version, "policy": self.policy, "obs": self.obs,
               "config": self.config, "latency": self.latency, "rate_hz": self.rate_hz}
        if self.obs == "tracks":  # the files and arithmetic the stack's settings resolve to
            from paddysim.loop.pipeline import stack_identity

            out["stack"] = stack_identity(self.config["perception"])
        return out


def calibrate_latency(setup: BenchmarkSetup) -> dict:
    """Resolve ``latency``: milliseconds as given, or ``auto``: the median wall ms per
    frame of detect + encode + track over a short drive of the first case, one thread
    per pool as in the workers (0 without a perception stack), rounded up to whole env
    steps."""
    from paddysim.envs import policies
    from paddysim.envs.latency import PerceptionLatency
    from paddysim.envs.paddy_avoid import PaddyAvoidEnv

    config = {**setup.config, "scenario": str(setup.cases[0].path), "obs": setup.obs}
    measured = None
    if setup.latency == "auto" and setup.obs == "tracks":
        from paddysim.sweep.worker import pin_threads

        pin_threads()  # measured as the workers run: one thread per pool
        env = PerceptionLatency(PaddyAvoidEnv(config=config))
        try:
            policy = policies.make("always_go", env)
            obs, info = env.reset(seed=0)
            times = []
            for _ in range(CALIBRATION_STEPS):
                obs, *_, info = env.step(policy(obs))
                times.append(info["latency"]["perception_ms"])
            kept = sorted(t for t in times[5:] if t is not None)
            measured = kept[len(kept) // 2] if kept else None
            dt = env.unwrapped.dt
        finally:
            env.close()
    else:
        dt = PaddyAvoidEnv(config={**config, "obs": "ground_truth"}).dt
    ms = float(measured or 0.0) if setup.latency == "auto" else float(setup.latency)
    steps = math.ceil(ms / 1000.0 / dt - 1e-9) if ms > 0 else 0
    applied = round(steps * dt, 6) if setup.rate_hz is None else round(ms / 1000.0, 6)
    return {"setting": setup.latency, "rate_hz": setup.rate_hz,
            "calibration_ms": None if measured is None else round(measured, 2),
            "latency_ms": round(ms, 2), "applied_latency_s": applied,
            "delay_steps": steps if setup.rate_hz is None else None, "env_dt_s": dt}


def read_rows(path: Path) -> dict[str, dict]:
    """episodes.jsonl → key → its newest row (a torn last line is ignored)."""
    rows: dict[str, dict] = {}
    if not path.is_file():
        return rows
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(row, dict) and "key" in row:
            rows[row["key"]] = row
    return rows


def _prepare(out: Path, setup: BenchmarkSetup) -> dict:
    """Check (or write) the out folder's config; the applied latency (measured once)."""
    out.mkdir(parents=True, exist_ok=True)
    config_path, latency_path = out / "benchmark_config.json", out / "latency.json"
    mine = json.loads(json.dumps(setup.fingerprint(), default=str))
    if config_path.is_file():
        try:
            theirs = json.loads(config_path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as err:
            raise InputError(f"{config_path}: not a benchmark config ({err}); use another "
                             "--out") from None
        if theirs != mine:
            differ = differing_keys(mine, theirs)
            raise InputError(f"--out {out}: it holds a benchmark of another configuration "
                             f"(differs in {', '.join(differ)}); resuming would mix the two. "
                             "Use another --out, or the same flags as before.")
    else:
        write_json_atomic(config_path, mine)
    if latency_path.is_file():
        return json.loads(latency_path.read_text(encoding="utf-8"))
    latency = calibrate_latency(setup)
    write_json_atomic(latency_path, latency)
    return latency


def plan(setup: BenchmarkSetup, latency: dict, thumbnails: Path | None = None
         ) -> list[EpisodeSpec]:
    """Every episode of the setup, case by case, seed by seed; ``thumbnails``: the folder
    their critical moments' JPEGs go to (None: none)."""
    return [EpisodeSpec(case=c.name, scenario=str(c.path), kind=c.kind, seed=s, obs=setup.obs,
                        policy=setup.policy, config=setup.config,
                        latency_s=latency["applied_latency_s"], rate_hz=setup.rate_hz,
                        condition=c.condition,
                        thumbnails=None if thumbnails is None else str(thumbnails))
            for c in setup.cases for s in setup.seeds]


def expected_drive_s(spec: EpisodeSpec) -> float:
    """Simulated seconds the machine needs for ``goal_distance`` m at its scenario speed:
    a cheap estimate of an episode's length (stops for a hazard come on top)."""
    from paddysim.scenario import load_scenario

    speed = float(load_scenario(spec.scenario).data["transplanter"]["speed"])
    return float(spec.config.get("goal_distance", 0.0)) / max(speed, 1e-6)


def longest_first(specs: list[EpisodeSpec]) -> list[EpisodeSpec]:
    """``specs`` in the order to hand them out: the longest expected drives first (a stable
    sort, one scenario read per case), so that the last episodes are short and no worker
    waits long at the end for one still running. Rows do not depend on the order."""
    expected: dict[str, float] = {}
    for spec in specs:
        if spec.scenario not in expected:
            expected[spec.scenario] = expected_drive_s(spec)
    return sorted(specs, key=lambda spec: -expected[spec.scenario])


def run_benchmark(setup: BenchmarkSetup, out: Path, backend,
                  progress: Callable[[dict], None] | None = None) -> dict:
    """Run what is left of ``setup`` on ``backend``, write the results into ``out`` and
    return benchmark.json's content (``new_episodes``: how many ran now)."""
    t0 = time.perf_counter()
    latency = _prepare(out, setup)
    specs = plan(setup, latency, out.resolve() / THUMBNAILS)
    rows = read_rows(out / EPISODES)
    todo = longest_first([s for s in specs if rows.get(s.key, {}).get("status") != "ok"])
    ran = 0
    try:
        if todo:
            with (out / EPISODES).open("a", encoding="utf-8") as log:
                gen = backend.run(todo)
                try:
                    for row in gen:
                        log.write(json.dumps(row, default=str) + "\n")
                        log.flush()
                        os.fsync(log.fileno())
                        rows[row["key"]] = row
                        ran += 1
                        if progress is not None:
                            progress(row)
                finally:
                    close = getattr(gen, "close", None)
                    if close is not None:
                        close()
    finally:
        report = build_report(setup, latency, [rows[s.key] for s in specs if s.key in rows])
        report["new_episodes"] = ran
        report["wall_s"] = round(time.perf_counter() - t0, 1)
        write_json_atomic(out / "benchmark.json", report)
        write_text_atomic(out / "summary.md", summary_markdown(report) + "\n")
        from paddysim.report import write_report_after

        write_report_after(out)
    return report


def build_report(setup: BenchmarkSetup, latency: dict, rows: list[dict]) -> dict:
    """benchmark.json's content from the episode rows."""
    by_case: dict[str, list[dict]] = {c.name: [] for c in setup.cases}
    for r in rows:
        by_case.setdefault(r["case"], []).append(r)
    kinds = {c.name: c.kind for c in setup.cases}
    cases = {}
    for name, case_rows in by_case.items():
        summary = scoring.case_summary(case_rows, kinds.get(name, "hazard"))
        summary["per_episode"] = sorted(case_rows, key=lambda r: r["seed"])
        cases[name] = summary
    measured = [r.get("perception_ms_median") for r in rows if r.get("status") == "ok"]
    latency = {**latency, "measured_ms_median": scoring._median(measured)}
    return {"benchmark": setup.version, "policy": setup.policy, "obs": setup.obs,
            "perception": setup.labels, "seeds": setup.seeds, "latency": latency,
            "env": {k: setup.config[k] for k in ("goal_distance", "time_limit", "randomize",
                                                 "collision") if k in setup.config},
            "overall": scoring.overall(rows),
            "by_condition": scoring.by_condition(rows),
            "episodes": sum(r.get("status") == "ok" for r in rows),
            "failed": sum(r.get("status") != "ok" for r in rows),
            "cases": cases}


def _f(v, digits: int = 2) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def case_table(report: dict) -> str:
    """The per-case Markdown table."""
    headers = ["case", "kind", "episodes", "collision", "contact stopped", "near miss",
               "finished", "detected", "recall", "first detection m", "time to track s",
               "min gap m", "stop s", "time lost s"]
    rows = []
    for name, c in report["cases"].items():
        kind = c["kind"]
        if kind == "hazard_free":
            kind = f"free (needless stops {_f(c.get('needless_stop_rate'))})"
        rows.append([name, kind, c["episodes"], _f(c["collision_rate"]),
                     _f(c["contact_while_stopped_rate"]), _f(c["near_miss_rate"]),
                     _f(c["finish_rate"]), _f(c["detected_rate"]), _f(c.get("recall")),
                     _f(c["first_detection_range_m"], 1), _f(c["time_to_track_s"]),
                     _f(c["min_distance_m"]), _f(c["stop_time_s"], 1),
                     _f(c["time_lost_s"], 1)])
    return markdown_table(headers, rows, ["l", "l"] + ["r"] * 12)


def condition_table(report: dict) -> str:
    """The by-condition Markdown table (empty string when the report has none)."""
    groups = report.get("by_condition") or {}
    if not groups:
        return ""
    return markdown_table(
        ["condition", "cases", "episodes", "recall", "first detection m", "collision"],
        [[name, g["cases"], g["episodes"], _f(g["recall"]),
          _f(g["first_detection_range_m"], 1), _f(g["collision_rate"])]
         for name, g in groups.items()], ["l"] + ["r"] * 5)


def overall_table(report: dict) -> str:
    """The overall score as a one-row Markdown table."""
    o = report["overall"]
    return markdown_table(
        ["score", "safety", "efficiency", "progress", "clean pass", "needless stops",
         "collisions", "hazard episodes", "hazard-free episodes"],
        [[_f(o["score"], 3), _f(o["safety"], 3), _f(o["efficiency"], 3),
          _f(o["progress"], 3), _f(o["clean_pass"], 3), _f(o["needless_stop_rate"], 2),
          o["collisions"], o["hazard_episodes"], o["hazard_free_episodes"]]])


def summary_markdown(report: dict) -> str:
    """summary.md: the setup, the overall score and the per-case table."""
    lat = report["latency"]
    setting = "auto" if lat["setting"] == "auto" else f"{lat['setting']} ms"
    rate = f", refreshed at {lat['rate_hz']:g} Hz" if lat.get("rate_hz") else ""
    perception = ", ".join(f"{k} {v}" for k, v in report["perception"].items()) or "-"
    lines = [f"# Hazard benchmark {report['benchmark']}", "",
             f"Policy `{report['policy']}`, obs `{report['obs']}` ({perception}), seeds "
             f"{report['seeds'][0]}..{report['seeds'][-1]}; {report['episodes']} episodes"
             + (f", {report['failed']} failed" if report["failed"] else "") + ".",
             f"Latency: {setting}{rate}; applied {lat['applied_latency_s']:g} s; measured "
             f"perception time per frame {_f(lat.get('measured_ms_median'), 1)} ms (median "
             "of the episodes' medians).", "", overall_table(report), "", case_table(report)]
    conditions = condition_table(report)
    if conditions:
        lines += ["", "By scene condition (recall: actor-frames in view that the stack had a "
                  "row on):", "", conditions]
    lines += ["", "score = safety × efficiency × progress (docs/benchmark.md)."]
    return "\n".join(lines)
