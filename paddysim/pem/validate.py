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
     "agreeing": k, "compared": n}
"""

from __future__ import annotations

from collections.abc import Callable

from paddysim.envs import evaluate
from perception.tables import markdown_table

MODES = ("ground_truth", "pem", "tracks")
SUMMARY_KEYS = ("collision_rate", "finish_rate", "mean_time_to_finish_s", "near_miss_rate",
                "collisions", "episodes", "contact_while_stopped_rate")


def cell(policy: str, scenario: str, modes: list[str], episodes: int, first_seed: int,
         config: dict, tolerance: float, progress: Callable[[], None] | None = None) -> dict:
    """One (policy, scenario) row: a summary per mode and the pem − tracks collision gap."""
    row: dict = {"policy": policy, "scenario": scenario}
    config = {**config, "scenario": scenario}
    if policy.endswith(".zip"):  # the env settings its spaces were trained with
        from paddysim.rl.saved import env_overrides

        config.update(env_overrides(policy))
    for mode in modes:
        result = evaluate.evaluate_mode(policy, mode, episodes, first_seed, config, progress)
        row[mode] = {k: result[k] for k in SUMMARY_KEYS} | {
            "per_episode": [{k: e[k] for k in ("seed", "collision", "reached_goal",
                                               "time_s", "min_distance_m",
                                               "contact_while_stopped")}
                            for e in result["per_episode"]]}
    if "pem" in row and "tracks" in row:
        gap = row["pem"]["collision_rate"] - row["tracks"]["collision_rate"]
        row["collision_gap"] = round(gap, 4)
        row["agree"] = bool(abs(gap) <= tolerance + 1e-9)
    else:
        row["collision_gap"], row["agree"] = None, None
    return row


def tally(report: dict) -> dict:
    """``report`` with ``agreeing`` / ``compared`` counted from its rows."""
    compared = [r for r in report["rows"] if r["agree"] is not None]
    report["compared"] = len(compared)
    report["agreeing"] = sum(1 for r in compared if r["agree"])
    return report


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
    return markdown_table(headers, rows)
