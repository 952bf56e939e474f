"""IoU, GIoU and CIoU of paired boxes, differentiable (the ``sim`` recipe's box loss).

* GIoU (Rezatofighi et al. 2019): ``IoU − (C − U) / C``, with C the smallest enclosing
  box's area and U the union: a gradient even for boxes that do not overlap.
* CIoU (Zheng et al. 2020): ``IoU − ρ² / c² − α·v``, with ρ the distance of the centres,
  c the enclosing box's diagonal, ``v = 4/π² (atan(w_gt/h_gt) − atan(w/h))²`` the aspect
  mismatch and ``α = v / (1 − IoU + v)`` (not differentiated).
"""

from __future__ import annotations

import math

import torch

_EPS = 1e-7


def paired_iou(pred: torch.Tensor, target: torch.Tensor, kind: str = "ciou") -> torch.Tensor:
    """``(P, 4)`` × ``(P, 4)`` boxes ``cx, cy, w, h`` (any one unit) → ``(P,)``.

    ``kind``: ``iou``, ``giou`` or ``ciou``.
    """
    return paired_iou_terms(pred, target, kind)[1]


def paired_iou_terms(pred: torch.Tensor, target: torch.Tensor, kind: str = "ciou"
                     ) -> tuple[torch.Tensor, torch.Tensor]:
    """``(plain IoU, the kind's IoU)`` of paired boxes, both ``(P,)`` (one computation)."""
    p1, p2 = pred[:, :2] - pred[:, 2:] / 2, pred[:, :2] + pred[:, 2:] / 2
    t1, t2 = target[:, :2] - target[:, 2:] / 2, target[:, :2] + target[:, 2:] / 2
    inter = (torch.min(p2, t2) - torch.max(p1, t1)).clamp(min=0).prod(-1)
    union = pred[:, 2:].prod(-1) + target[:, 2:].prod(-1) - inter + _EPS
    iou = inter / union
    if kind == "iou":
        return iou, iou
    enclose = torch.max(p2, t2) - torch.min(p1, t1)
    if kind == "giou":
        area = enclose.prod(-1) + _EPS
        return iou, iou - (area - union) / area
    if kind != "ciou":
        raise ValueError(f"unknown IoU kind {kind!r}")
    diag2 = enclose.pow(2).sum(-1) + _EPS
    rho2 = (pred[:, :2] - target[:, :2]).pow(2).sum(-1)
    v = (4 / math.pi**2) * (torch.atan(target[:, 2] / (target[:, 3] + _EPS))
                             - torch.atan(pred[:, 2] / (pred[:, 3] + _EPS))).pow(2)
    with torch.no_grad():
        alpha = v / (v - iou + (1 + _EPS))
    return iou, iou - rho2 / diag2 - alpha * v
