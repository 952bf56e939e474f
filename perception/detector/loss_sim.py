"""The ``sim`` recipe's loss: many positives, an IoU-family box loss, IoU objectness.

Against the paper's Eq. 1–4 (loss.py), three changes, each switchable for ablations:

* positives from :func:`assign.assign` (``multi``: every fitting anchor at up to three
  cells; ``single``: the paper's one);
* the box term is ``1 − CIoU`` (or GIoU) of the decoded box against the ground truth,
  averaged over positives: it optimises overlap itself, where squared offsets weigh a
  pixel the same on any box;
* the objectness target at a positive is that prediction's IoU with its ground truth
  (detached, ≥ 0) instead of 1 (``obj_target="one"`` keeps 1), so that the score ranks
  tight boxes first; binary cross-entropy over every prediction, no ignore rule, each
  scale's mean weighted by ``balance``; ``obj_pos_weight`` > 1 weighs the positives'
  terms that much more than the negatives' (the score must rank a positive's boxes by
  their IoU, and the positives are about 1 % of the predictions).

Weights follow YOLOv5's defaults rescaled to two classes and two scales (box 0.05,
objectness 1.0, class 0.5 · C/80, each × 3 / scales); the total is multiplied by the batch
size so that it is a sum over images, like loss.py's.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch.nn import functional as F

from perception.detector.assign import assign
from perception.detector.box_iou import paired_iou_terms
from perception.detector.decode import MAX_LOG_WH, cell_offsets, split_maps


@dataclass(frozen=True)
class SimLossConfig:
    """Switches and weights of :func:`sim_loss` (see the module docstring)."""

    assign: str = "multi"           # multi | single
    neighbours: bool = True
    anchor_ratio: float = 4.0
    box: str = "ciou"               # ciou | giou
    obj_target: str = "iou"         # iou | one
    box_weight: float = 0.05
    obj_weight: float = 1.0
    obj_pos_weight: float = 1.0     # objectness BCE weight at positives (negatives: 1)
    cls_weight: float = 0.5 * 2 / 80
    balance: tuple[float, ...] = (0.4, 1.0, 4.0)  # per scale, coarsest first (as YOLOv5's)


def sim_loss(maps: list[torch.Tensor], targets: torch.Tensor, anchors: torch.Tensor,
             strides: tuple[int, ...], num_classes: int, xy_scale: float = 2.0,
             cfg: SimLossConfig = SimLossConfig()) -> tuple[torch.Tensor, dict[str, float]]:
    """Loss of one batch, in loss.py's layout.

    Args:
        maps: raw maps per scale, coarsest first, ``(B, 3·(5+C), H, W)``.
        targets: ``(M, 6)`` rows ``batch_index, class, x1, y1, x2, y2`` in input pixels.
        anchors: ``(S, 3, 2)`` px of this input. strides: px per cell per scale.
        num_classes: C. xy_scale: the model's centre decode (decode.py).

    Returns:
        ``(total, parts)``; parts hold floats ``loss``, ``conf``, ``class``, ``bbox``, and per
        scale s ``output_{s}_loss`` and ``output_{s}_{conf|class|bbox}``, plus ``mean_iou``
        (of the positives' decoded boxes: how tight the boxes are, during training).
    """
    batch = maps[0].shape[0]
    grids = [(m.shape[-2], m.shape[-1]) for m in maps]
    positives = assign(targets, anchors, strides, grids, cfg.assign, cfg.anchor_ratio,
                       cfg.neighbours)
    scale_factor = 3.0 / len(maps)
    total = maps[0].new_zeros(())
    parts: dict[str, float] = {}
    sums = {"conf": 0.0, "class": 0.0, "bbox": 0.0}
    iou_sum, iou_n = 0.0, 0
    for s, (raw, pos) in enumerate(zip(maps, positives, strict=True)):
        p = split_maps(raw, num_classes)
        tobj = torch.zeros(p.shape[:4], dtype=p.dtype, device=p.device)
        lbox = p.new_zeros(())
        lcls = p.new_zeros(())
        if len(pos.batch):
            resp = p[pos.batch, pos.anchor, pos.gj, pos.gi]
            pxy = cell_offsets(resp[:, :2], xy_scale)
            pwh = torch.exp(resp[:, 2:4].clamp(max=MAX_LOG_WH)) * pos.anchor_wh
            plain, iou = paired_iou_terms(torch.cat([pxy, pwh], 1),
                                          torch.cat([pos.offset, pos.wh], 1), cfg.box)
            lbox = (1.0 - iou).mean()
            with torch.no_grad():
                score = iou.clamp(min=0).to(p.dtype) if cfg.obj_target == "iou" else 1.0
                tobj[pos.batch, pos.anchor, pos.gj, pos.gi] = score
                iou_sum += float(plain.sum())
                iou_n += len(iou)
            cls_t = F.one_hot(targets[pos.target, 1].long(), num_classes).to(p.dtype)
            lcls = F.binary_cross_entropy_with_logits(resp[:, 5:], cls_t)
        if cfg.obj_pos_weight != 1.0 and len(pos.batch):
            weight = torch.ones_like(tobj)
            weight[pos.batch, pos.anchor, pos.gj, pos.gi] = cfg.obj_pos_weight
            lobj = F.binary_cross_entropy_with_logits(p[..., 4], tobj, weight=weight)
        else:
            lobj = F.binary_cross_entropy_with_logits(p[..., 4], tobj)
        balance = cfg.balance[s] if s < len(cfg.balance) else 1.0
        terms = {"conf": lobj * balance * cfg.obj_weight, "class": lcls * cfg.cls_weight,
                 "bbox": lbox * cfg.box_weight}
        scale_loss = sum(terms.values()) * scale_factor * batch
        total = total + scale_loss
        for name, value in terms.items():
            v = float(value.detach()) * scale_factor
            parts[f"output_{s}_{name}"] = v
            sums[name] += v
        parts[f"output_{s}_loss"] = float(scale_loss.detach()) / batch
    parts.update(sums)
    parts["loss"] = float(total.detach()) / batch
    parts["mean_iou"] = iou_sum / max(iou_n, 1)
    return total, parts
