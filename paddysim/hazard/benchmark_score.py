"""Scoring the hazard benchmark: per case over its seeds, the overall score, and the
regression rule of ``--baseline``. Pure functions on episode rows
(:mod:`paddysim.hazard.benchmark_episode`) and on benchmark.json dictionaries.

Per case (``ok`` episodes only): ``collision_rate``, ``contact_while_stopped_rate``,
``contact_while_driving_away_rate``, ``contact_rate``, ``near_miss_rate``,
``finish_rate``; ``detected_rate`` (episodes whose critical actor the policy ever had a
row on); ``first_detection_range_m`` (the median over the episodes that detected it, m)
and ``first_detection_range_min_m``; ``time_to_track_s`` (median); ``min_distance_m``
(the least body gap over the seeds) and ``mean_min_distance_m``; ``stop_time_s`` and
``time_lost_s`` (means; time lost over the episodes that finished);
``needless_stop_rate`` (hazard-free cases: the share of episodes in which the machine
stopped at all); ``recall`` (rendered modes: the frames in which an actor showed and the
stack had a row on it, over the frames in which an actor showed, pooled over the seeds).

By condition (:func:`by_condition`): the same recall, the median first-detection range
and the collision rate pooled over the cases of each scene condition, so a user sees what
low sun, overcast, haze or a shaking camera does to their stack.

The overall score (each in 0..1, higher is better), kept simple on purpose:

- ``safety``: the share of hazard episodes without a collision (the machine driving into
  someone). Contacts with the stopped machine are reported beside it
  (``clean_pass``: the share of hazard episodes with no contact of any kind), not hidden
  in it;
- ``efficiency``: over the hazard-free episodes, the mean of ``free_time_s / time_s``
  (1 = no time lost; 0 for an episode that never reached the goal), so a policy that
  stops for nothing loses here;
- ``progress``: the share of hazard episodes that reached the goal (stopping for ever in
  front of a hazard is safe but gets nowhere);
- ``score = safety × efficiency × progress``: "always stop" scores 0 (no progress),
  "always go" scores its safety.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

RANGE_TOLERANCE_M = 1.0  # --baseline: a first-detection range may fall this much (m)


def _rate(rows: list[dict], key: str) -> float | None:
    return round(sum(bool(r.get(key)) for r in rows) / len(rows), 4) if rows else None


def _median(values: Iterable) -> float | None:
    kept = [float(v) for v in values if v is not None]
    return round(float(np.median(kept)), 3) if kept else None


def _mean(values: Iterable) -> float | None:
    kept = [float(v) for v in values if v is not None]
    return round(float(np.mean(kept)), 3) if kept else None


def _min(values: Iterable) -> float | None:
    kept = [float(v) for v in values if v is not None]
    return round(min(kept), 3) if kept else None


def case_summary(rows: list[dict], kind: str) -> dict:
    """Aggregates over one case's episode rows (module docstring)."""
    ok = [r for r in rows if r.get("status") == "ok"]
    out = {
        "kind": kind, "episodes": len(ok), "failed": len(rows) - len(ok),
        "collision_rate": _rate(ok, "collision"),
        "contact_while_stopped_rate": _rate(ok, "contact_while_stopped"),
        "contact_while_driving_away_rate": _rate(ok, "contact_while_driving_away"),
        "contact_rate": _rate(ok, "contact"),
        "near_miss_rate": _rate(ok, "near_miss"),
        "finish_rate": _rate(ok, "reached_goal"),
        "detected_rate": _rate([r for r in ok if r.get("detected") is not None], "detected"),
        "first_detection_range_m": _median(r.get("first_detection_range_m") for r in ok),
        "first_detection_range_min_m": _min(r.get("first_detection_range_m") for r in ok),
        "stack_first_detection_range_m": _median(r.get("stack_first_detection_range_m")
                                                 for r in ok),
        "time_to_track_s": _median(r.get("time_to_track_s") for r in ok),
        "min_distance_m": _min(r.get("min_distance_m") for r in ok),
        "mean_min_distance_m": _mean(r.get("min_distance_m") for r in ok),
        "stop_time_s": _mean(r.get("stop_time_s") for r in ok),
        "time_lost_s": _mean(r.get("time_lost_s") for r in ok),
        "perception_ms_median": _median(r.get("perception_ms_median") for r in ok),
        "recall": _recall(ok),
    }
    if kind == "hazard_free":
        out["needless_stop_rate"] = _rate(ok, "stopped")
    return out


def _recall(rows: list[dict]) -> float | None:
    """Detected over visible actor-frames, pooled over ``rows`` (None when none showed)."""
    visible = sum(int(r.get("visible_frames") or 0) for r in rows)
    detected = sum(int(r.get("detected_frames") or 0) for r in rows)
    return round(detected / visible, 4) if visible else None


def by_condition(rows: list[dict]) -> dict[str, dict]:
    """Per scene condition (the rows' ``condition``), over its ``ok`` episodes: how many
    cases and episodes, ``recall`` (pooled), ``first_detection_range_m`` (median over the
    hazard episodes that detected their critical actor) and ``collision_rate`` (hazard
    episodes); conditions in name order, ``noon`` first."""
    ok = [r for r in rows if r.get("status") == "ok"]
    names = sorted({r.get("condition") or "noon" for r in ok},
                   key=lambda n: (n != "noon", n))
    out = {}
    for name in names:
        mine = [r for r in ok if (r.get("condition") or "noon") == name]
        hazard = [r for r in mine if r["kind"] == "hazard"]
        out[name] = {"cases": len({r.get("case") for r in mine}), "episodes": len(mine),
                     "recall": _recall(mine),
                     "first_detection_range_m": _median(r.get("first_detection_range_m")
                                                        for r in hazard),
                     "collision_rate": _rate(hazard, "collision")}
    return out


def _efficiency(row: dict) -> float:
    """free_time_s / time_s of one hazard-free episode; 0 when it never reached the goal."""
    if not row.get("reached_goal") or not row.get("time_s"):
        return 0.0
    return min(1.0, float(row["free_time_s"]) / float(row["time_s"]))


def overall(rows: list[dict]) -> dict:
    """The overall score over every ``ok`` episode row (module docstring)."""
    ok = [r for r in rows if r.get("status") == "ok"]
    hazard = [r for r in ok if r["kind"] == "hazard"]
    free = [r for r in ok if r["kind"] == "hazard_free"]
    safety = round(1.0 - sum(r["collision"] for r in hazard) / len(hazard), 4) \
        if hazard else None
    clean = round(1.0 - sum(bool(r["contact"]) for r in hazard) / len(hazard), 4) \
        if hazard else None
    progress = _rate(hazard, "reached_goal")
    efficiency = round(float(np.mean([_efficiency(r) for r in free])), 4) if free else None
    parts = [safety, efficiency, progress]
    score = round(math.prod(p for p in parts if p is not None), 4) \
        if any(p is not None for p in parts) else None
    return {"score": score, "safety": safety, "efficiency": efficiency, "progress": progress,
            "clean_pass": clean, "needless_stop_rate": _rate(free, "stopped"),
            "hazard_episodes": len(hazard), "hazard_free_episodes": len(free),
            "collisions": sum(r["collision"] for r in hazard),
            "contacts_while_stopped": sum(bool(r.get("contact_while_stopped")) for r in hazard),
            "time_lost_s": _mean(r.get("time_lost_s") for r in free)}


def regressions(new: dict, old: dict, range_tolerance: float = RANGE_TOLERANCE_M
                ) -> list[str]:
    """What got worse from benchmark.json ``old`` to ``new``, one line each: a case (in
    both) whose collision rate rose, or whose median first-detection range fell by more
    than ``range_tolerance`` m (or that the policy detected before and no longer does)."""
    out = []
    for name, case in new.get("cases", {}).items():
        before = old.get("cases", {}).get(name)
        if before is None:
            continue
        c_new, c_old = case.get("collision_rate"), before.get("collision_rate")
        if c_new is not None and c_old is not None and c_new > c_old + 1e-9:
            out.append(f"{name}: collision rate rose from {c_old:.2f} to {c_new:.2f}")
        r_new = case.get("first_detection_range_m")
        r_old = before.get("first_detection_range_m")
        if r_old is not None and r_new is None:
            out.append(f"{name}: first detected at {r_old:.1f} m before, never now")
        elif r_old is not None and r_new < r_old - range_tolerance:
            out.append(f"{name}: first-detection range fell from {r_old:.1f} m to "
                       f"{r_new:.1f} m (tolerance {range_tolerance:g} m)")
    return out
