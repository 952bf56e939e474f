"""The critical moments of each hazard (a ground-truth actor) in a run: the frame it came
closest, the frame it was first detected, and the frames its track id switched.

Matching follows the scores' rules: a detection or track counts for an actor at IoU >= 0.5
with its visible box; an ID switch is CLEAR's (per frame a Hungarian assignment preferring
the track matched in the previous frame; a switch is a match whose track id differs from
the actor's last matched one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from perception.boxes import iou_xyxy

MIN_IOU = 0.5


@dataclass(frozen=True)
class Hazard:
    """One actor's figures over the run (frames count from 1; distances in metres)."""

    actor_id: int
    class_name: str
    first_visible: int | None
    first_detected: int | None
    detected_distance: float | None  # at the first detection
    first_tracked: int | None
    closest_frame: int
    min_distance: float
    id_switches: int
    track_ids: tuple[int, ...]


@dataclass(frozen=True)
class Moment:
    """A frame worth a thumbnail: ``kind`` is ``closest``, ``first detection`` or
    ``ID switch``; ``text`` its caption."""

    frame: int
    actor_id: int
    kind: str
    text: str


def _boxes_by_frame(frames: np.ndarray, boxes: np.ndarray) -> dict[int, np.ndarray]:
    out: dict[int, np.ndarray] = {}
    for f in np.unique(frames):
        out[int(f)] = boxes[frames == f]
    return out


def analyse(gt: dict[int, list[dict]], det_frames: np.ndarray, det_boxes: np.ndarray,
            trk_frames: np.ndarray, trk_ids: np.ndarray, trk_boxes: np.ndarray
            ) -> tuple[list[Hazard], list[Moment]]:
    """Hazards and moments of a run.

    Args:
        gt: frame → ``gt.jsonl`` records (``actor_id``, ``class_name``, ``visible_box``
            ``[x1, y1, x2, y2]`` or null, ``distance`` m).
        det_frames, det_boxes: ``(N,)`` frames and ``(N, 4)`` xyxy boxes of detections.
        trk_frames, trk_ids, trk_boxes: ``(M,)``, ``(M,)`` and ``(M, 4)`` xyxy of tracks.

    Returns:
        hazards sorted by actor id; moments sorted by frame, actor and kind.
    """
    dets = _boxes_by_frame(det_frames, det_boxes)
    trk_rows = {int(f): np.flatnonzero(trk_frames == f) for f in np.unique(trk_frames)}
    info: dict[int, dict] = {}
    last_match: dict[int, int] = {}
    prev_match: dict[int, int] = {}
    moments: list[Moment] = []
    for frame in sorted(gt):
        recs = sorted(gt[frame], key=lambda r: r["actor_id"])
        for r in recs:
            a = info.setdefault(r["actor_id"], {
                "cls": r["class_name"], "vis": None, "det": None, "det_d": None, "trk": None,
                "close": frame, "dmin": float(r["distance"]), "sw": 0, "ids": set()})
            if float(r["distance"]) < a["dmin"]:
                a["close"], a["dmin"] = frame, float(r["distance"])
        seen = [r for r in recs if r.get("visible_box") is not None]
        if not seen:
            prev_match = {}
            continue
        g_boxes = np.array([r["visible_box"] for r in seen], float)
        for r in seen:
            a = info[r["actor_id"]]
            a["vis"] = a["vis"] or frame
        d = dets.get(frame)
        if d is not None and len(d):
            hit = iou_xyxy(g_boxes, d).max(axis=1) >= MIN_IOU
            for r, ok in zip(seen, hit, strict=True):
                a = info[r["actor_id"]]
                if ok and a["det"] is None:
                    a["det"], a["det_d"] = frame, float(r["distance"])
        rows = trk_rows.get(frame)
        matched: dict[int, int] = {}
        if rows is not None and len(rows):
            ids, sim = trk_ids[rows], iou_xyxy(g_boxes, trk_boxes[rows])
            cont = np.array([[prev_match.get(r["actor_id"]) == t for t in ids] for r in seen])
            score = np.where(sim >= MIN_IOU, 1000.0 * cont + sim, 0.0)
            for i, j in zip(*linear_sum_assignment(-score), strict=True):
                if score[i, j] > 0:
                    matched[seen[i]["actor_id"]] = int(ids[j])
        for actor, tid in sorted(matched.items()):
            a = info[actor]
            a["trk"] = a["trk"] or frame
            a["ids"].add(tid)
            old = last_match.get(actor)
            if old is not None and old != tid:
                a["sw"] += 1
                moments.append(Moment(frame, actor, "ID switch",
                                      f"frame {frame}: actor {actor} track {old} -> {tid}"))
            last_match[actor] = tid
        prev_match = matched
    hazards = []
    for actor in sorted(info):
        a = info[actor]
        hazards.append(Hazard(actor, a["cls"], a["vis"], a["det"], a["det_d"], a["trk"],
                              a["close"], a["dmin"], a["sw"], tuple(sorted(a["ids"]))))
        moments.append(Moment(a["close"], actor, "closest",
                              f"frame {a['close']}: actor {actor} closest, "
                              f"{a['dmin']:.1f} m"))
        if a["det"] is not None:
            moments.append(Moment(a["det"], actor, "first detection",
                                  f"frame {a['det']}: actor {actor} first detected at "
                                  f"{a['det_d']:.1f} m"))
    moments.sort(key=lambda m: (m.frame, m.actor_id, m.kind))
    return hazards, moments


def pick(hazards: list[Hazard], moments: list[Moment], max_actors: int = 8,
         max_switches: int = 6) -> list[Moment]:
    """The moments to draw: those of the ``max_actors`` hazards that came closest, and the
    first ``max_switches`` ID switches (frame order)."""
    near = sorted(hazards, key=lambda h: (h.min_distance, h.actor_id))[:max_actors]
    keep = {h.actor_id for h in near}
    switches = [m for m in moments if m.kind == "ID switch"][:max_switches]
    chosen = [m for m in moments if m.kind != "ID switch" and m.actor_id in keep] + switches
    return sorted(chosen, key=lambda m: (m.frame, m.actor_id, m.kind))
