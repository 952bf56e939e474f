"""Class-aware non-maximum suppression in numpy (no torchvision).

Greedy NMS: keep the highest-scoring box, drop every box of the same class whose IoU with
it exceeds the threshold, repeat. Boxes of different classes never suppress each other
(done by offsetting each class's boxes far apart).
"""

from __future__ import annotations

import numpy as np

from perception.boxes import iou_xyxy
from perception.detector.defaults import BOX_MERGE as BOX_MERGE  # re-exported: its old home
from perception.errors import InputError


def check_box_merge(value: object, where: str = "box_merge") -> float:
    """``value`` as a merge IoU in [0, 1) (0 = off); anything else is an InputError
    naming ``where`` (the setting or flag it came from)."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0 <= value < 1:
        raise InputError(f"{where} = {value!r}: must be an IoU in [0, 1) (0 = off).")
    return float(value)


def nms(boxes: np.ndarray, scores: np.ndarray, iou_threshold: float) -> np.ndarray:
    """Greedy single-class NMS over ``(N, 4)`` x1, y1, x2, y2 boxes and ``(N,)`` scores;
    returns kept indices, highest score first. IoU is :func:`perception.boxes.iou_xyxy`
    (a degenerate box suppresses nothing and is suppressed by nothing)."""
    order = np.argsort(-scores, kind="stable")
    boxes = boxes[order]
    keep: list[int] = []
    alive = np.ones(len(order), dtype=bool)
    for i in range(len(order)):
        if not alive[i]:
            continue
        keep.append(i)
        rest = np.nonzero(alive[i + 1 :])[0] + i + 1
        if len(rest) == 0:
            break
        iou = iou_xyxy(boxes[i:i + 1], boxes[rest])[0]
        alive[rest[iou > iou_threshold]] = False
    return order[np.array(keep, dtype=np.int64)]


def batched_nms(
    boxes: np.ndarray, scores: np.ndarray, classes: np.ndarray, iou_threshold: float
) -> np.ndarray:
    """Class-aware NMS over ``(N, 4)`` boxes, ``(N,)`` scores and ``(N,)`` class ids."""
    if len(boxes) == 0:
        return np.zeros(0, dtype=np.int64)
    offset = classes.astype(np.float64)[:, None] * (float(np.abs(boxes).max()) * 2.0 + 1.0)
    return nms(boxes.astype(np.float64) + offset, scores, iou_threshold)


def merge_clusters(boxes: np.ndarray, scores: np.ndarray, classes: np.ndarray,
                   kept: np.ndarray, merge_iou: float) -> np.ndarray:
    """Each kept box replaced by the score²-weighted mean of its cluster.

    The cluster of kept box ``k`` is every box of its class (``k`` itself included, the
    suppressed ones too) whose IoU with ``k`` exceeds ``merge_iou``. The regression of
    neighbouring cells and anchors scatters around the object's true edges; averaging
    the confident ones cancels part of that scatter (about +0.025 IoU on boxes ≥ 64 px
    in the probe of the shipped weights' card). Squared scores keep the best box
    dominant. Args: ``boxes (N, 4)`` x1, y1, x2, y2; ``scores (N,)``; ``classes (N,)``;
    ``kept (K,)`` indices into them. Returns the merged ``(K, 4)`` boxes (float64).
    """
    if len(kept) == 0:
        return np.zeros((0, 4), dtype=np.float64)
    boxes = boxes.astype(np.float64)
    iou = iou_xyxy(boxes[kept], boxes)
    member = (iou > merge_iou) & (classes[kept][:, None] == classes[None, :])
    member[np.arange(len(kept)), kept] = True  # a degenerate box still keeps itself
    weight = member * (scores.astype(np.float64) ** 2)[None, :]
    return (weight @ boxes) / np.maximum(weight.sum(axis=1, keepdims=True), 1e-12)
