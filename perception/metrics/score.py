"""Score MOTChallenge ground truth against tracks (and detections): the report's numbers.

Which ground truth counts: a GT row is "don't care" (neither hit nor miss, and a hypothesis
covering it is no false positive; see :func:`perception.metrics.sequence.dont_care_keep`)
when ``active == 0``, ``visibility < min_visibility``, box height ``< min_height`` px, or its
class is neither 1 (person) nor 2 (water_buffalo). A class of -1 or 0 (not given) reads as
person, a visibility of -1 (not given) as fully visible.

Per-class tracking evaluates each class's GT against the tracks of that class. When the
tracks carry no class (our ``tracks.txt`` writes -1), each track takes the class of the GT it
overlaps most (:func:`perception.metrics.classes.attribute_by_overlap`); a track overlapping
no GT counts in every class (as does a track whose own class is neither 1 nor 2).
``per_class_source`` in the result says which rule applied. The overall numbers pool all
counted classes and match regardless of class.
Detections are handled the same way for per-class detection scores.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from perception.errors import InputError
from perception.metrics.classes import CLASS_NAMES, UNASSIGNED, attribute_by_overlap, has_classes
from perception.metrics.clear import CLEAR
from perception.metrics.combine import sequence_counts
from perception.metrics.detection import match_detections, per_distance, summarise
from perception.metrics.hota import HOTA
from perception.metrics.identity import Identity
from perception.metrics.sequence import Sequence, build_sequence, dont_care_keep
from perception.mot_io import MotRows, read_mot, rows_from_array
from perception.score_defaults import MIN_HEIGHT, MIN_VISIBILITY

Rows = MotRows | np.ndarray


def evaluate_sequence(seq: Sequence, counts: bool = False) -> dict:
    """CLEAR, Identity and HOTA of one sequence, as one flat dict of plain numbers.

    Keys: ``MOTA, MOTP, IDF1, HOTA, DetA, AssA, IDSW, Frag, FP, FN, MT, ML`` (the report's),
    and ``PT, CLR_TP, MODA, IDP, IDR, IDTP, IDFP, IDFN, LocA, DetRe, DetPr, AssRe, AssPr,
    num_frames, num_gt_ids, num_tracker_ids, num_gt_dets, num_tracker_dets``. HOTA-family
    values are means over the 19 alphas, as TrackEval summarises them. With ``counts``,
    also ``counts``: what the sequence adds to a TrackEval-style combination over
    sequences (:func:`perception.metrics.combine.sequence_counts`).
    """
    clear = CLEAR().eval_sequence(seq)
    ident = Identity().eval_sequence(seq)
    hota = HOTA().eval_sequence(seq)
    out: dict[str, float | int] = {
        "MOTA": float(clear["MOTA"]),
        "MOTP": float(clear["MOTP"]),
        "IDF1": float(ident["IDF1"]),
    }
    for key in ("HOTA", "DetA", "AssA"):
        out[key] = float(np.mean(hota[key]))
    out.update({
        "IDSW": int(clear["IDSW"]), "Frag": int(clear["Frag"]),
        "FP": int(clear["CLR_FP"]), "FN": int(clear["CLR_FN"]),
        "MT": int(clear["MT"]), "ML": int(clear["ML"]), "PT": int(clear["PT"]),
        "CLR_TP": int(clear["CLR_TP"]), "MODA": float(clear["MODA"]),
        "IDP": float(ident["IDP"]), "IDR": float(ident["IDR"]),
        "IDTP": int(ident["IDTP"]), "IDFP": int(ident["IDFP"]), "IDFN": int(ident["IDFN"]),
    })
    for key in ("LocA", "DetRe", "DetPr", "AssRe", "AssPr"):
        out[key] = float(np.mean(hota[key]))
    out.update(num_frames=seq.num_frames, num_gt_ids=seq.num_gt_ids,
               num_tracker_ids=seq.num_tracker_ids, num_gt_dets=seq.num_gt_dets,
               num_tracker_dets=seq.num_tracker_dets)
    if counts:
        out["counts"] = sequence_counts(clear, ident, hota)
    return out


def _as_rows(rows: Rows, kind: str) -> MotRows:
    return rows if isinstance(rows, MotRows) else rows_from_array(np.asarray(rows), kind)


def gt_classes_and_care(gt: MotRows, min_visibility: float, min_height: float):
    """``(G,)`` int class of each GT row and ``(G,)`` bool "counts" (not don't-care)."""
    cls = np.where(gt.cls <= 0, 1, gt.cls)
    vis = np.where(gt.visibility < 0, 1.0, gt.visibility)
    care = ((gt.active != 0) & (vis >= min_visibility) & (gt.box[:, 3] >= min_height)
            & np.isin(cls, list(CLASS_NAMES)))
    return cls, care


def _hyp_classes(gt: MotRows, gt_cls: np.ndarray, hyp: MotRows, groups: np.ndarray):
    if has_classes(hyp.cls):
        return np.where(np.isin(hyp.cls, list(CLASS_NAMES)), hyp.cls, UNASSIGNED), "hypothesis class"
    cls = attribute_by_overlap(gt.frame, gt.box, gt_cls, hyp.frame, hyp.box, groups)
    return cls, "gt overlap"


def score_tracking(gt: MotRows, gt_cls: np.ndarray, care: np.ndarray, tracks: MotRows,
                   num_frames: int) -> dict:
    """Tracking scores overall (:func:`evaluate_sequence` keys, ``counts`` included) plus
    ``per_class``."""
    trk = tracks.select(dont_care_keep(gt.frame, gt.box, care, tracks.frame, tracks.box))
    counted, cls = gt.select(care), gt_cls[care]

    def evaluate(g: MotRows, t: MotRows, counts: bool = False) -> dict:
        return evaluate_sequence(build_sequence(g.frame, g.id, g.box, t.frame, t.id, t.box,
                                                num_frames=num_frames), counts)

    out = evaluate(counted, trk, counts=True)
    trk_cls, source = _hyp_classes(counted, cls, trk, trk.id)
    out["per_class"] = {
        name: evaluate(counted.select(cls == cid),
                       trk.select((trk_cls == cid) | (trk_cls == UNASSIGNED)))
        for cid, name in CLASS_NAMES.items()
    }
    out["per_class_source"] = source
    return out


def score_detection(gt: MotRows, gt_cls: np.ndarray, care: np.ndarray, dets: MotRows,
                    distances: np.ndarray | None = None) -> dict:
    """Detection scores overall, ``per_class`` and (with distances) ``per_distance``."""
    det = dets.select(dont_care_keep(gt.frame, gt.box, care, dets.frame, dets.box))
    counted, cls = gt.select(care), gt_cls[care]

    def matches(g: MotRows, d: MotRows):
        return match_detections(g.frame, g.box, d.frame, d.box, d.conf)

    overall = matches(counted, det)
    out = summarise(overall)
    det_cls, source = _hyp_classes(counted, cls, det, np.arange(len(det)))
    out["per_class"] = {
        name: summarise(matches(counted.select(cls == cid),
                                det.select((det_cls == cid) | (det_cls == UNASSIGNED))))
        for cid, name in CLASS_NAMES.items()
    }
    out["per_class_source"] = source
    if distances is not None:
        out["per_distance"] = per_distance(overall, np.asarray(distances, float)[care])
    else:
        out["per_distance"] = {}
    return out


def score_arrays(
    gt: Rows,
    tracks: Rows,
    dets: Rows | None = None,
    min_visibility: float = MIN_VISIBILITY,
    min_height: float = MIN_HEIGHT,
    distances: np.ndarray | None = None,
) -> dict:
    """Score rows laid out like MOTChallenge files (see :mod:`perception.mot_io`).

    Args:
        gt: ``(G, >=6)`` array ``frame, id, x, y, w, h, active, class, visibility`` or MotRows.
        tracks: ``(T, >=6)`` array ``frame, id, x, y, w, h, conf, class, ...`` or MotRows.
        dets: optional ``(D, >=6)`` array ``frame, -1, x, y, w, h, conf, class, ...``.
        min_visibility: GT visible below this fraction is don't-care.
        min_height: GT boxes lower than this (px) are don't-care.
        distances: optional ``(G,)`` float distance (m) of each GT row, for ``per_distance``.

    Returns:
        ``{"tracking": {...}, "detection": {...}}`` (``detection`` only with ``dets``); see
        :func:`evaluate_sequence`, :func:`score_tracking` and :func:`score_detection`.
    """
    if not (np.isfinite(min_visibility) and np.isfinite(min_height)):
        raise InputError("min_visibility and min_height must be finite numbers.")
    gt_rows, trk_rows = _as_rows(gt, "gt"), _as_rows(tracks, "tracks")
    det_rows = None if dets is None else _as_rows(dets, "dets")
    if distances is not None and len(np.asarray(distances).reshape(-1)) != len(gt_rows):
        raise InputError(f"{gt_rows.source}: {len(np.asarray(distances).reshape(-1))} distances "
                         f"given for {len(gt_rows)} ground-truth rows; give one per row.")
    num_frames = int(max(r.frame.max(initial=0) for r in (gt_rows, trk_rows, det_rows)
                         if r is not None))
    gt_cls, care = gt_classes_and_care(gt_rows, min_visibility, min_height)
    result = {"tracking": score_tracking(gt_rows, gt_cls, care, trk_rows, num_frames)}
    if det_rows is not None:
        result["detection"] = score_detection(gt_rows, gt_cls, care, det_rows, distances)
    return result


def frames_apart(gt: MotRows, hyp: MotRows) -> str | None:
    """A one-line note when ``gt`` and ``hyp`` (both non-empty) share no frame: such files
    score as all misses and all false positives (as TrackEval scores them), which is
    usually a mistake in the input; None when they overlap or one is empty."""
    if not len(gt) or not len(hyp) or np.intersect1d(gt.frame, hyp.frame).size:
        return None
    return (f"{hyp.source} holds frames {hyp.frame.min()}-{hyp.frame.max()} and {gt.source} "
            f"frames {gt.frame.min()}-{gt.frame.max()}: no frame in common, so every "
            "ground-truth box counts as missed and every hypothesis box as a false positive.")


def score_files(
    gt_path: str | Path,
    tracks_path: str | Path,
    dets_path: str | Path | None = None,
    min_visibility: float = MIN_VISIBILITY,
    min_height: float = MIN_HEIGHT,
    distances: np.ndarray | None = None,
) -> dict:
    """:func:`score_arrays` on MOTChallenge text files (``distances`` per GT file row)."""
    gt = read_mot(gt_path, "gt")
    tracks = read_mot(tracks_path, "tracks")
    dets = None if dets_path is None else read_mot(dets_path, "dets")
    return score_arrays(gt, tracks, dets, min_visibility, min_height, distances)
