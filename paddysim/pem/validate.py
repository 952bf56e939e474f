"""``paddysim pem validate``: is the model good enough to stand in for the real stack?

Each baseline policy runs on each scenario under ``obs="pem"`` and under real
``obs="tracks"`` (and ``ground_truth``, for reference) on the same episode seeds, so the
worlds, the actors' draws and the world noise are the same and only perception differs.
A (policy, scenario) cell *agrees* when its collision rates under ``pem`` and under
``tracks`` differ by at most ``tolerance`` (0.1 by default, the issue's figure).

The result is a dict (written as JSON by the command)::

    {"model": pem file, "episodes": N, "seeds": [first, last], "tolerance": 0.1,
     "modes": [...], "rows": [{"policy", "scenario",
                               "ground_truth" | "pem" | "tracks": {collision_rate,
                                   finish_rate, mean_time_to_finish_s, near_miss_rate,
                                   contact_while_stopped_rate, per_episode: [...]},
                               "collision_gap": pem − tracks (None without both),
                               "agree": bool | None}],
     "agreeing": k, "compared": n,
     "policy_level": {...}}   # see rank_agreement

A run is made of *jobs*, one per (policy, scenario, mode): ``episodes`` episodes of one
policy in one mode (:func:`run_job`). ``results`` keeps each finished job's summary under
``"POLICY|SCENARIO|MODE"``, so a rerun with the same settings and ``--json`` does only the
jobs still missing, and ``--workers N`` runs N jobs at a time in fresh processes (one
thread per pool each). Rows are rebuilt from ``results`` after every job.

Policy level (:func:`rank_agreement`): per policy, pooled over its scenarios, the
collision rate and the mean time to finish under ``pem`` and under ``tracks``; |Δ
collision| per policy; and the Spearman rank correlation between ``pem`` and ``tracks``
over the policies, of the time to finish and of the collision rate (ties take average
ranks; None where a side is constant or fewer than 3 policies have both), with the number
of distinct real-track collision rates, since a correlation over ties proves nothing.
"""

from __future__ import annotations

from collections.abc import Callable

from paddysim.envs import evaluate
from perception.tables import markdown_table

MODES = ("ground_truth", "pem", "tracks")
MODEL_FREE_MODES = ("ground_truth", "tracks")  # their jobs do not read the error model
SUMMARY_KEYS = ("collision_rate", "finish_rate", "mean_time_to_finish_s", "near_miss_rate",
                "collisions", "episodes", "contact_while_stopped_rate")


def job_key(policy: str, scenario: str, mode: str) -> str:
    """The key of a job's summary in ``results``."""
    return f"{policy}|{scenario}|{mode}"


def run_job(policy: str, scenario: str, mode: str, episodes: int, first_seed: int,
            config: dict, progress: Callable[[], None] | None = None) -> dict:
    """``episodes`` episodes of ``policy`` on ``scenario`` in ``mode``: the summary kept
    in a row (:data:`SUMMARY_KEYS` and the episodes' outcomes)."""
    config = {**config, "scenario": scenario}
    if policy.endswith(".zip"):  # the env settings its spaces were trained with
        from paddysim.rl.saved import env_overrides

        config.update(env_overrides(policy))
    result = evaluate.evaluate_mode(policy, mode, episodes, first_seed, config, progress)
    return {k: result[k] for k in SUMMARY_KEYS} | {
        "per_episode": [{k: e[k] for k in ("seed", "collision", "reached_goal", "time_s",
                                           "min_distance_m", "contact_while_stopped")}
                        for e in result["per_episode"]]}


def run_job_in_worker(args: tuple) -> tuple[str, dict]:
    """:func:`run_job` in a pool process, one thread per pool (``args`` as run_job's)."""
    from paddysim.sweep.worker import pin_threads

    pin_threads()
    policy, scenario, mode = args[:3]
    return job_key(policy, scenario, mode), run_job(*args)


def make_row(policy: str, scenario: str, modes: list[str], results: dict,
             tolerance: float) -> dict:
    """The (policy, scenario) row from the jobs' summaries in ``results`` (the modes that
    have one) and the pem − tracks collision gap."""
    row: dict = {"policy": policy, "scenario": scenario}
    for mode in modes:
        if job_key(policy, scenario, mode) in results:
            row[mode] = results[job_key(policy, scenario, mode)]
    if "pem" in row and "tracks" in row:
        gap = row["pem"]["collision_rate"] - row["tracks"]["collision_rate"]
        row["collision_gap"] = round(gap, 4)
        row["agree"] = bool(abs(gap) <= tolerance + 1e-9)
    else:
        row["collision_gap"], row["agree"] = None, None
    return row


def tally(report: dict) -> dict:
    """``report`` with ``agreeing`` / ``compared`` counted from its rows and, where it
    names its policies, the policy-level agreement."""
    compared = [r for r in report["rows"] if r["agree"] is not None]
    report["compared"] = len(compared)
    report["agreeing"] = sum(1 for r in compared if r["agree"])
    if report.get("policies"):
        report["policy_level"] = rank_agreement(report["rows"], report["policies"],
                                                report.get("tolerance", 0.1))
    return report


def _pooled(cells: list[dict]) -> tuple[float | None, float | None]:
    """(collision rate, mean time to finish s) over the episodes of ``cells``."""
    episodes = [e for c in cells for e in c.get("per_episode", [])]
    if not episodes:
        return None, None
    rate = sum(bool(e["collision"]) for e in episodes) / len(episodes)
    times = [e["time_s"] for e in episodes if e["reached_goal"]]
    return round(rate, 4), (round(float(sum(times) / len(times)), 3) if times else None)


def spearman(a: list[float], b: list[float]) -> float | None:
    """Spearman's rank correlation of paired values (average ranks for ties); None with
    fewer than 3 pairs or when either side is constant."""
    if len(a) < 3 or len(set(a)) < 2 or len(set(b)) < 2:
        return None
    from scipy.stats import spearmanr

    return round(float(spearmanr(a, b).statistic), 4)


def rank_agreement(rows: list[dict], policies: list[str], tolerance: float = 0.1) -> dict:
    """Per policy (pooled over the scenarios its rows have under both pem and tracks) the
    collision rate and mean time to finish under each mode with |Δ collision|, and
    Spearman's ρ between pem and tracks over the policies that have both (module
    docstring)."""
    per_policy = {}
    for name in policies:
        # only the scenarios run under both: pem and tracks pooled over the same episodes
        mine = [r for r in rows if r["policy"] == name and "pem" in r and "tracks" in r]
        entry: dict = {"scenarios": len(mine)}
        for mode in ("ground_truth", "pem", "tracks"):
            cells = [r[mode] for r in mine if mode in r]
            if cells:
                rate, time_s = _pooled(cells)
                entry[mode] = {"collision_rate": rate, "mean_time_to_finish_s": time_s,
                               "episodes": sum(len(c.get("per_episode", [])) for c in cells)}
        if "pem" in entry and "tracks" in entry:
            gap = entry["pem"]["collision_rate"] - entry["tracks"]["collision_rate"]
            entry["collision_gap"] = round(gap, 4)
            entry["within_tolerance"] = bool(abs(gap) <= tolerance + 1e-9)
        per_policy[name] = entry
    both = [e for e in per_policy.values() if "collision_gap" in e]
    timed = [e for e in both if e["pem"]["mean_time_to_finish_s"] is not None
             and e["tracks"]["mean_time_to_finish_s"] is not None]
    return {
        "per_policy": per_policy,
        "compared_policies": len(both),
        "within_tolerance": sum(e["within_tolerance"] for e in both),
        "spearman_collision_rate": spearman([e["pem"]["collision_rate"] for e in both],
                                            [e["tracks"]["collision_rate"] for e in both]),
        "spearman_time_to_finish": spearman(
            [e["pem"]["mean_time_to_finish_s"] for e in timed],
            [e["tracks"]["mean_time_to_finish_s"] for e in timed]),
        "distinct_tracks_collision_rates": len({e["tracks"]["collision_rate"] for e in both}),
    }


def markdown(report: dict) -> str:
    """The rows as a Markdown table: per mode collision rate / finish rate / mean time
    ("not run" where a row lacks a mode, e.g. rows merged from several reports)."""
    modes = report["modes"]
    headers = ["policy", "scenario", *(f"{m} coll. / fin. / time s" for m in modes),
               "pem − tracks", "agree"]

    def fmt(v, pattern="{:.2f}"):
        return "–" if v is None else pattern.format(v)

    rows = []
    for r in report["rows"]:
        cells = [f"{fmt(r[m]['collision_rate'])} / {fmt(r[m]['finish_rate'])} / "
                 f"{fmt(r[m]['mean_time_to_finish_s'], '{:.1f}')}" if m in r else "not run"
                 for m in modes]
        gap = "–" if r["collision_gap"] is None else f"{r['collision_gap']:+.2f}"
        agree = "–" if r["agree"] is None else ("yes" if r["agree"] else "**no**")
        rows.append([r["policy"], r["scenario"], *cells, gap, agree])
    table = markdown_table(headers, rows)
    level = report.get("policy_level")
    if not level or not level["compared_policies"]:
        return table
    per = [[name, fmt(e["pem"]["collision_rate"]), fmt(e["tracks"]["collision_rate"]),
            f"{e['collision_gap']:+.2f}", fmt(e["pem"]["mean_time_to_finish_s"], "{:.1f}"),
            fmt(e["tracks"]["mean_time_to_finish_s"], "{:.1f}")]
           for name, e in level["per_policy"].items() if "collision_gap" in e]
    return "\n".join([
        table, "", "Per policy, pooled over the scenarios:", "",
        markdown_table(["policy", "pem coll.", "tracks coll.", "pem − tracks",
                        "pem time s", "tracks time s"], per), "",
        f"Spearman pem vs tracks over {level['compared_policies']} policies: collision rate "
        f"{fmt(level['spearman_collision_rate'])}, time to finish "
        f"{fmt(level['spearman_time_to_finish'])}; {level['within_tolerance']} of "
        f"{level['compared_policies']} policies within ±{report.get('tolerance', 0.1):g}; "
        f"{level['distinct_tracks_collision_rates']} distinct real-track collision rates."])
