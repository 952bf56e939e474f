"""Fit a perception error model from closed-loop run folders (``paddysim pem fit``).

Per frame, each ground-truth object (an actor that projects into the image) is matched to
the frame's detections and to its tracks (IoU >= ``match_iou``, one to one). From that:

- **detection**: trials and hits per (class, posture, range bin, visibility bin) — the
  model estimates the detection probability from them, backing off to coarser keys where
  a cell has few trials (:mod:`paddysim.pem.model`);
- **tracked**: the same for "a track covers it", by range only (the curve the sampler must
  reproduce; used by the report and the checks);
- **box noise** of matched tracks against the visible box: centre x / width, bottom edge /
  height, log width and log height ratios (mean, standard deviation and lag-1
  autocorrelation along each object's frames), from objects with visibility >= 0.5;
- **tracking**: confirmation delay (frames from the first detection of an untracked object
  to its first track), track loss (P no track at t | tracked at t-1 and detected at t),
  coasting (P tracked at t | tracked and detected at t-1, missed at t), ID switches (P the
  id changes between two tracked frames);
- **false tracks**: track ids that cover no object in most of their frames: births per
  minute, their durations (frames) and boxes (divided by the image size);
- **blind zone**: the largest range r such that every range bin below r with data has a
  tracked share under one half — where the camera no longer keeps a track.

Version 2 adds (see :mod:`paddysim.pem.edges`, :mod:`paddysim.pem.border` and
:mod:`paddysim.pem.chain`):

- **box_bias**: the mean offset (bias) and spread of each box edge of matched tracks
  against the amodal box, per class and range bin, from objects at least half seen and
  inside the image; the sampler applies these instead of ``box_noise`` (kept for the
  report and for comparison);
- **box_border** (with ``border``: ``paddysim pem fit --border``): where the amodal box
  ends below the image (a body cut by the bottom edge, near the machine), the quantiles of
  the tracked box's bottom as a share of the image height, per class and range bin;
- **miss_chain**: hit → miss and miss → hit transition counts per range bin along each
  object's consecutive frames in view (correlated misses).
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from paddysim.pem import bins
from paddysim.pem.border import fit_border
from paddysim.pem.chain import count_transitions
from paddysim.pem.edges import fit_edges
from paddysim.pem.match import assign
from paddysim.pem.runs import Run, load_run
from paddysim.pem.states import object_states, stretches

FORMAT, VERSION = "paddysim-pem", 2
VERSIONS = (1, 2)  # the versions the loader reads
MATCH_IOU = 0.3
MAX_SAMPLES = 400  # false-track boxes kept
CAMERA_BEHIND_FRONT = 0.08  # m: the camera (1.72 m ahead of the rear axle) vs the front (1.8)


def _box(rec: dict) -> list[float]:
    return rec["visible_box"] if rec.get("visible_box") is not None else rec["amodal_box"]


def _errors(gt: list[float], trk: np.ndarray) -> tuple[float, float, float, float]:
    gw, gh = gt[2] - gt[0], gt[3] - gt[1]
    tw, th = float(trk[2] - trk[0]), float(trk[3] - trk[1])
    return (((trk[0] + trk[2]) / 2 - (gt[0] + gt[2]) / 2) / gw, (trk[3] - gt[3]) / gh,
            math.log(max(tw, 1e-3) / gw), math.log(max(th, 1e-3) / gh))


class _Tally:
    def __init__(self) -> None:
        self.det = Counter()  # (class, posture, rbin, vbin) → trials
        self.det_hits = Counter()
        self.trk = Counter()  # rbin → trials
        self.trk_hits = Counter()
        self.noise: list[list[tuple]] = []  # per object, its error sequence (None = gap)
        self.delays: list[int] = []
        self.loss = [0, 0]  # events, opportunities
        self.coast = [0, 0]
        self.switch = [0, 0]
        self.false_durations: list[int] = []
        self.false_boxes: list[list[float]] = []
        self.frames = 0
        self.actor_frames = 0
        self.minutes = 0.0


def _tally_run(run: Run, tally: _Tally, min_iou: float) -> None:
    per_actor: dict[int, dict[int, tuple]] = defaultdict(dict)  # actor → frame → state
    track_frames: dict[int, list[bool]] = defaultdict(list)  # track id → covers an object
    track_boxes: dict[int, list[np.ndarray]] = defaultdict(list)
    for f in range(1, run.frames + 1):
        recs = run.gt.get(f, [])
        boxes = np.array([_box(r) for r in recs], float).reshape(-1, 4)
        dets = run.dets.get(f, np.zeros((0, 5)))
        ids, tboxes = run.tracks.get(f, (np.zeros(0, int), np.zeros((0, 4))))
        to_det = assign(boxes, dets[:, :4], min_iou)
        to_trk = assign(boxes, tboxes, min_iou)
        covered = set(to_trk.values())
        for j, tid in enumerate(ids):
            track_frames[int(tid)].append(j in covered)
            track_boxes[int(tid)].append(tboxes[j])
        for i, rec in enumerate(recs):
            r = run.ground_range(rec)
            rb, vb = bins.range_bin(r), bins.visibility_bin(float(rec["visibility"]))
            key = (rec["class_name"], rec["posture"], rb, vb)
            detected, j = i in to_det, to_trk.get(i)
            tally.det[key] += 1
            tally.det_hits[key] += detected
            tally.trk[rb] += 1
            tally.trk_hits[rb] += j is not None
            err = None
            if j is not None and rec.get("visible_box") is not None \
                    and float(rec["visibility"]) >= 0.5:
                err = _errors(rec["visible_box"], tboxes[j])
            tid = int(ids[j]) if j is not None else None
            per_actor[int(rec["actor_id"])][f] = (detected, tid, err)
            tally.actor_frames += 1
    tally.frames += run.frames
    tally.minutes += run.frames / run.rate / 60.0
    for frames in per_actor.values():
        _tally_actor(frames, tally)
    for tid, covers in track_frames.items():
        if sum(covers) < 0.5 * len(covers):
            tally.false_durations.append(len(covers))
            b = np.mean(track_boxes[tid], axis=0)
            tally.false_boxes.append([round(float(b[0]) / run.width, 4),
                                      round(float(b[1]) / run.height, 4),
                                      round(float(b[2]) / run.width, 4),
                                      round(float(b[3]) / run.height, 4)])


def _tally_actor(frames: dict[int, tuple], tally: _Tally) -> None:
    """Delays, losses, coasting and switches along one object's frames (gaps end a run)."""
    seq: list[tuple] = []
    first_detected = None
    prev_f = None
    for f in sorted(frames):
        detected, tid, err = frames[f]
        if prev_f is not None and f != prev_f + 1:  # out of view in between: a new stretch
            first_detected = None
            seq.append(None)
        prev = frames.get(f - 1)
        if prev is not None:
            p_det, p_tid, _ = prev
            if p_tid is not None and detected:
                tally.loss[1] += 1
                tally.loss[0] += tid is None
            if p_tid is not None and p_det and not detected:
                tally.coast[1] += 1
                tally.coast[0] += tid is not None
            if p_tid is not None and tid is not None:
                tally.switch[1] += 1
                tally.switch[0] += tid != p_tid
        if tid is None:
            if detected and first_detected is None:
                first_detected = f
        else:
            if first_detected is not None:
                tally.delays.append(f - first_detected)
            first_detected = None
        seq.append(err)
        prev_f = f
    tally.noise.append(seq)


def _noise(tally: _Tally) -> dict:
    flat = np.array([e for seq in tally.noise for e in seq if e is not None], float)
    if len(flat) < 2:
        return {"mean": [0.0] * 4, "std": [0.0] * 4, "rho": [0.0] * 4, "samples": len(flat)}
    mean, std = flat.mean(axis=0), flat.std(axis=0)
    num, den = np.zeros(4), np.zeros(4)
    for seq in tally.noise:
        for a, b in zip(seq[:-1], seq[1:], strict=True):
            if a is not None and b is not None:
                num += (np.array(a) - mean) * (np.array(b) - mean)
                den += 1
    rho = np.where((den > 0) & (std > 0), num / np.maximum(den, 1) / np.maximum(std ** 2,
                                                                               1e-12), 0.0)
    return {"mean": [round(float(v), 5) for v in mean], "std": [round(float(v), 5) for v in std],
            "rho": [round(float(np.clip(v, 0.0, 0.99)), 4) for v in rho],
            "samples": len(flat)}


def _rate(pair: list[int]) -> float:
    return round(pair[0] / pair[1], 5) if pair[1] else 0.0


def blind_zone(trials: list[int], hits: list[int]) -> float:
    """m: the upper edge of the farthest range bin, counting out from the camera, such that
    it and every bin with trials before it are tracked in under half of their frames; bins
    without trials are skipped; 0 when the nearest bin with trials is tracked."""
    edge = 0.0
    for i, (n, k) in enumerate(zip(trials, hits, strict=True)):
        if n == 0:
            continue
        if k / n >= 0.5:
            break
        edge = bins.RANGE_EDGES[i + 1]
    return edge


def fit(paths: list[str | Path], min_iou: float = MATCH_IOU, max_age_frames: int = 30,
        border: bool = False) -> dict:
    """The model (a JSON-ready dict) from the run folders ``paths``; with ``border``, its
    ``box_border`` section too."""
    tally = _Tally()
    runs = [load_run(p) for p in paths]
    rates = {run.rate for run in runs}
    edge_samples: list[tuple] = []
    border_samples: list[tuple[str, int, float]] = []
    sequences: list[tuple[list[int], list[bool]]] = []
    for k, run in enumerate(runs):
        _tally_run(run, tally, min_iou)
        for actor, frames in sorted(object_states(run, min_iou).items()):
            for s in frames:
                edge_samples.append((s.record["class_name"], s.range_bin, (k, actor),
                                     s.edge_error))
                if s.bottom_share is not None:
                    border_samples.append((s.record["class_name"], s.range_bin,
                                           s.bottom_share))
            for part in stretches(frames):
                sequences.append(([s.range_bin for s in part], [s.detected for s in part]))
    n_bins = len(bins.RANGE_EDGES) - 1
    trk_trials = [tally.trk[i] for i in range(n_bins)]
    trk_hits = [tally.trk_hits[i] for i in range(n_bins)]
    zone = blind_zone(trk_trials, trk_hits)
    delays = Counter(tally.delays)
    rng = np.random.default_rng(0)  # only to thin the kept false boxes, reproducibly
    boxes = tally.false_boxes
    if len(boxes) > MAX_SAMPLES:
        boxes = [boxes[i] for i in sorted(rng.choice(len(boxes), MAX_SAMPLES, replace=False))]
    return {
        "format": FORMAT, "version": VERSION,
        "fitted_from": {"runs": [str(r.path) for r in runs], "frames": tally.frames,
                        "actor_frames": tally.actor_frames,
                        "minutes": round(tally.minutes, 3),
                        "rate_hz": sorted(rates)[0] if len(rates) == 1 else sorted(rates)},
        "match_iou": min_iou,
        "bins": {"range_m": list(bins.RANGE_EDGES), "visibility": list(bins.VISIBILITY_EDGES)},
        "detection": {"min_trials": 5, "cells": [
            {"class": c, "posture": p, "range_bin": rb, "visibility_bin": vb,
             "trials": n, "hits": tally.det_hits[(c, p, rb, vb)]}
            for (c, p, rb, vb), n in sorted(tally.det.items())]},
        "tracked": {"trials": trk_trials, "hits": trk_hits},
        "box_noise": _noise(tally),
        "box_bias": fit_edges(edge_samples),
        **({"box_border": fit_border(border_samples, n_bins)} if border else {}),
        "miss_chain": count_transitions(sequences, n_bins),
        "tracking": {
            "confirmation_delay_frames": {"values": sorted(delays),
                                          "counts": [delays[v] for v in sorted(delays)]},
            "loss_per_frame": _rate(tally.loss), "loss_events": tally.loss,
            "coast_prob": _rate(tally.coast), "coast_events": tally.coast,
            "id_switch_per_frame": _rate(tally.switch), "id_switch_events": tally.switch,
            "max_age_frames": max_age_frames,
        },
        "false_tracks": {
            "per_minute": round(len(tally.false_durations) / tally.minutes, 4)
            if tally.minutes else 0.0,
            "count": len(tally.false_durations),
            "duration_frames": sorted(tally.false_durations),
            "boxes": boxes,
        },
        "blind_zone": {"range_m": zone,
                       "ahead_of_front_m": round(max(zone - CAMERA_BEHIND_FRONT, 0.0), 3),
                       "rule": "upper edge of the farthest range bin (m from the camera) "
                               "that, with every nearer bin with data, is tracked in under "
                               "half of its frames; out of view is blind too"},
    }
