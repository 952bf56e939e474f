"""Per-frame detection scoring: strict and matched-only mIoU, precision, recall, AP@0.5.

Definitions (all boxes ``x, y, w, h`` in px; ``G`` GT rows, ``D`` detection rows):

- **strict mIoU**: per frame, GT and detections are matched one-to-one by Hungarian
  assignment maximising the summed IoU; the mean over GT boxes of the IoU with the partner,
  a GT box without one scoring 0.
- **TP / FP / FN**: per frame, Hungarian assignment on IoU with pairs below ``threshold`` (0.5)
  forbidden; precision ``TP / D``, recall ``TP / G``.
- **matched-only mIoU** (the paper's reading): the mean IoU of those TP pairs.
- **AP@0.5**: VOC-style. Detections ranked by score (stable for ties); in its frame each takes
  the GT box it overlaps most, a TP if that IoU >= ``threshold`` and the box is still free,
  else an FP; AP is the area under the all-point interpolated precision-recall curve.

Ratios with an empty denominator are 0 (TrackEval's ``max(1, n)`` convention).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.boxes import iou_xywh
from perception.metrics.matching import match_boxes
from perception.metrics.sequence import frame_pairs

_EPS = np.finfo(float).eps


@dataclass(frozen=True)
class DetectionMatches:
    """Per-box outcome of matching detections to GT over a sequence.

    Attributes:
        gt_strict_iou: ``(G,)`` IoU with the strict (any-IoU Hungarian) partner, 0 if none.
        gt_hit: ``(G,)`` bool, matched at IoU >= threshold.
        gt_hit_iou: ``(G,)`` IoU of that match, 0 if none.
        det_hit: ``(D,)`` bool, the detection is a TP of the thresholded assignment.
        det_voc_tp: ``(D,)`` bool, the detection is a TP of the VOC greedy (AP) matching.
        det_score: ``(D,)`` float detection scores.
        det_voc_gt: ``(D,)`` int index of the GT box a VOC TP took, −1 for an FP.
    """

    gt_strict_iou: np.ndarray
    gt_hit: np.ndarray
    gt_hit_iou: np.ndarray
    det_hit: np.ndarray
    det_voc_tp: np.ndarray
    det_score: np.ndarray
    det_voc_gt: np.ndarray | None = None


def match_detections(
    gt_frames: np.ndarray,
    gt_boxes: np.ndarray,
    det_frames: np.ndarray,
    det_boxes: np.ndarray,
    det_scores: np.ndarray,
    threshold: float = 0.5,
) -> DetectionMatches:
    """Match detections to GT frame by frame (see the module doc for the three matchings).

    Args:
        gt_frames, det_frames: ``(G,)`` / ``(D,)`` int frame numbers from 1.
        gt_boxes, det_boxes: ``(G, 4)`` / ``(D, 4)`` float ``x, y, w, h`` in px.
        det_scores: ``(D,)`` float confidences (higher is surer).
        threshold: IoU for a true positive.
    """
    gt_frames = np.asarray(gt_frames, dtype=np.int64).reshape(-1)
    det_frames = np.asarray(det_frames, dtype=np.int64).reshape(-1)
    gt_boxes = np.asarray(gt_boxes, dtype=float).reshape(-1, 4)
    det_boxes = np.asarray(det_boxes, dtype=float).reshape(-1, 4)
    det_scores = np.asarray(det_scores, dtype=float).reshape(-1)
    n_gt, n_det = len(gt_frames), len(det_frames)
    strict, hit_iou = np.zeros(n_gt), np.zeros(n_gt)
    gt_hit, det_hit, voc_tp = np.zeros(n_gt, bool), np.zeros(n_det, bool), np.zeros(n_det, bool)
    voc_gt = np.full(n_det, -1, dtype=np.int64)
    for g, d in frame_pairs(gt_frames, det_frames):
        iou = iou_xywh(gt_boxes[g], det_boxes[d])
        rows, cols = match_boxes(iou, None)
        strict[g[rows]] = iou[rows, cols]

        rows, cols = match_boxes(iou, threshold - _EPS, gate="before")
        gt_hit[g[rows]] = True
        hit_iou[g[rows]] = iou[rows, cols]
        det_hit[d[cols]] = True

        taken = np.zeros(len(g), bool)
        best = np.argmax(iou, axis=0)
        for j in np.argsort(-det_scores[d], kind="stable"):
            k = best[j]
            if iou[k, j] >= threshold - _EPS and not taken[k]:
                taken[k] = True
                voc_tp[d[j]] = True
                voc_gt[d[j]] = g[k]
    return DetectionMatches(strict, gt_hit, hit_iou, det_hit, voc_tp, det_scores, voc_gt)


def average_precision(scores: np.ndarray, is_tp: np.ndarray, num_gt: int) -> float:
    """VOC all-point interpolated AP.

    Args:
        scores: ``(D,)`` detection scores.
        is_tp: ``(D,)`` bool, TP flag of each detection (from a greedy matching in score order).
        num_gt: number of GT boxes; 0 gives AP 0.
    """
    if num_gt <= 0 or len(scores) == 0:
        return 0.0
    order = np.argsort(-np.asarray(scores, dtype=float), kind="stable")
    tp = np.cumsum(np.asarray(is_tp, dtype=float)[order])
    fp = np.cumsum(1.0 - np.asarray(is_tp, dtype=float)[order])
    recall = np.concatenate([[0.0], tp / num_gt, [1.0]])
    precision = np.concatenate([[0.0], tp / np.maximum(tp + fp, _EPS), [0.0]])
    precision = np.maximum.accumulate(precision[::-1])[::-1]
    step = np.nonzero(recall[1:] != recall[:-1])[0]
    return float(np.sum((recall[step + 1] - recall[step]) * precision[step + 1]))


def summarise(m: DetectionMatches, gt_mask: np.ndarray | None = None,
              det_mask: np.ndarray | None = None, with_det_side: bool = True) -> dict:
    """Scores over the selected GT (``(G,)`` bool) and detections (``(D,)`` bool).

    Returns ``mIoU, mIoU_matched, recall, n_gt, TP, FN`` and, when ``with_det_side``,
    ``precision, AP50, n_det, FP`` as plain Python numbers.
    """
    gm = np.ones(len(m.gt_hit), bool) if gt_mask is None else np.asarray(gt_mask, bool)
    dm = np.ones(len(m.det_hit), bool) if det_mask is None else np.asarray(det_mask, bool)
    n_gt, tp_gt = int(gm.sum()), int(m.gt_hit[gm].sum())
    out = {
        "mIoU": float(m.gt_strict_iou[gm].sum() / max(1, n_gt)),
        "mIoU_matched": float(m.gt_hit_iou[gm].sum() / max(1, tp_gt)),
        "recall": tp_gt / max(1, n_gt),
        "n_gt": n_gt,
        "TP": tp_gt,
        "FN": n_gt - tp_gt,
    }
    if with_det_side:
        n_det, tp_det = int(dm.sum()), int(m.det_hit[dm].sum())
        out.update(
            precision=tp_det / max(1, n_det),
            AP50=average_precision(m.det_score[dm], m.det_voc_tp[dm], n_gt),
            n_det=n_det,
            FP=n_det - tp_det,
        )
    return out


DISTANCE_BANDS: dict[str, tuple[float, float]] = {"0-10": (0.0, 10.0), "10-20": (10.0, 20.0),
                                                   "20-40": (20.0, 40.0)}
"""Distance bands in metres, ``[low, high)`` from the camera; GT beyond 40 m is in none."""


def per_distance(m: DetectionMatches, gt_distances: np.ndarray) -> dict[str, dict]:
    """GT-side scores (``mIoU, mIoU_matched, recall, n_gt, TP, FN``) per distance band.

    ``gt_distances``: ``(G,)`` float distance of each GT box in metres. Precision and AP are
    not split by distance: a false positive has no ground-truth distance.
    """
    dist = np.asarray(gt_distances, dtype=float).reshape(-1)
    return {name: summarise(m, (dist >= lo) & (dist < hi), with_det_side=False)
            for name, (lo, hi) in DISTANCE_BANDS.items()}


HEIGHT_BANDS: dict[str, tuple[float, float]] = {"<24": (0.0, 24.0), "24-64": (24.0, 64.0),
                                                 ">=64": (64.0, np.inf)}
"""Box-height bands in pixels of the source image, ``[low, high)``."""


def per_height(m: DetectionMatches, gt_heights: np.ndarray, det_heights: np.ndarray
               ) -> dict[str, dict]:
    """Full scores (``mIoU, mIoU_matched, recall, precision, AP50`` …) per height band.

    The matching is done once over all boxes (:func:`match_detections`); a band then
    takes its GT boxes, the detections that matched one of them, and the unmatched
    detections whose own height lies in the band. A detection that matched a GT box of
    another band is left out (neither TP nor FP), as COCO's area ranges do.

    Args:
        gt_heights: ``(G,)`` px. det_heights: ``(D,)`` px.
    """
    if m.det_voc_gt is None:
        raise ValueError("per_height needs matches from match_detections (det_voc_gt)")
    gh = np.asarray(gt_heights, dtype=float).reshape(-1)
    dh = np.asarray(det_heights, dtype=float).reshape(-1)
    out = {}
    for name, (lo, hi) in HEIGHT_BANDS.items():
        gm = (gh >= lo) & (gh < hi)
        matched = m.det_voc_gt >= 0
        dm = np.where(matched, gm[np.clip(m.det_voc_gt, 0, None)] if len(gh) else False,
                      (dh >= lo) & (dh < hi))
        out[name] = summarise(m, gm, dm)
    return out
