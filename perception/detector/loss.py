"""The training loss of the paper's Eq. 1–4, reported per scale and per term.

``L = L_conf + L_class + L_bbox`` (Eq. 1), summed over scales and divided by the batch size:

* ``L_conf`` (Eq. 2): binary cross-entropy of σ(objectness) against 1 at responsible
  predictions and 0 elsewhere — except that non-responsible predictions whose decoded box
  overlaps a ground truth by more than ``ignore_iou`` are left out (YOLOv3's rule).
* ``L_class`` (Eq. 3): sigmoid binary cross-entropy per class at responsible predictions.
* ``L_bbox`` (Eq. 4): squared error of the offsets ``σ(tx), σ(ty), tw, th`` against the
  ground truth's, weighted by ``2 − w·h / S²`` as in YOLOv3 so that small boxes count.

The responsible prediction for a ground truth is the anchor (over all scales) with the best
shape IoU, at the cell that holds the box centre.
"""

from __future__ import annotations

import torch
from torch.nn import functional as F

from perception.detector.decode import MAX_LOG_WH, cell_grid, split_maps


def _wh_iou(wh_a: torch.Tensor, wh_b: torch.Tensor) -> torch.Tensor:
    """Shape IoU ``(N, 2)`` × ``(K, 2)`` → ``(N, K)``."""
    inter = torch.min(wh_a[:, None], wh_b[None]).prod(-1)
    return inter / (wh_a.prod(-1)[:, None] + wh_b.prod(-1)[None] - inter).clamp(min=1e-9)


def _box_iou(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """IoU ``(N, 4)`` × ``(M, 4)`` xyxy → ``(N, M)``."""
    lt = torch.max(a[:, None, :2], b[None, :, :2])
    rb = torch.min(a[:, None, 2:], b[None, :, 2:])
    inter = (rb - lt).clamp(min=0).prod(-1)
    area_a = (a[:, 2:] - a[:, :2]).clamp(min=0).prod(-1)
    area_b = (b[:, 2:] - b[:, :2]).clamp(min=0).prod(-1)
    return inter / (area_a[:, None] + area_b[None] - inter).clamp(min=1e-9)


def yolo_loss(
    maps: list[torch.Tensor],
    targets: torch.Tensor,
    anchors: torch.Tensor,
    strides: tuple[int, ...],
    num_classes: int,
    ignore_iou: float = 0.5,
) -> tuple[torch.Tensor, dict[str, float]]:
    """Loss of one batch.

    Args:
        maps: raw maps per scale, coarsest first, ``(B, 3·(5+C), H, W)``.
        targets: ``(M, 6)`` rows ``batch_index, class, x1, y1, x2, y2`` in input pixels.
        anchors: ``(S, 3, 2)`` anchor sizes in pixels of this input.
        strides: input pixels per cell for each scale.
        num_classes: C.
        ignore_iou: overlap above which a non-responsible prediction is not penalised.

    Returns:
        ``(total loss tensor, parts)`` where parts holds floats ``loss``, ``conf``, ``class``,
        ``bbox`` and, for each scale s, ``output_{s}_loss`` and ``output_{s}_{term}``.
    """
    batch = maps[0].shape[0]
    area = float(maps[0].shape[-1] * maps[0].shape[-2] * strides[0] ** 2)  # input W·H, px²
    flat_anchors = anchors.reshape(-1, 2)
    gt_boxes = targets[:, 2:6]
    gt_wh = (gt_boxes[:, 2:] - gt_boxes[:, :2]).clamp(min=1e-3)
    gt_xy = (gt_boxes[:, :2] + gt_boxes[:, 2:]) / 2
    best = _wh_iou(gt_wh, flat_anchors).argmax(dim=1) if len(targets) else targets[:, 0].long()
    parts: dict[str, float] = {}
    total = maps[0].new_zeros(())
    sums = {"conf": 0.0, "class": 0.0, "bbox": 0.0}
    for s, (raw, stride) in enumerate(zip(maps, strides, strict=True)):
        p = split_maps(raw, num_classes)
        _, _, h, w, _ = p.shape
        sel = (best // 3) == s
        b_idx = targets[sel, 0].long()
        a_idx = best[sel] % 3
        gxy = gt_xy[sel] / stride
        gi = gxy[:, 0].long().clamp(0, w - 1)
        gj = gxy[:, 1].long().clamp(0, h - 1)
        obj_t = torch.zeros(p.shape[:4], dtype=p.dtype, device=p.device)
        obj_t[b_idx, a_idx, gj, gi] = 1.0
        noobj = obj_t == 0
        with torch.no_grad():  # YOLOv3's ignore rule on decoded predictions
            xy = (torch.sigmoid(p[..., :2]) + cell_grid(h, w, p.device)) * stride
            wh = torch.exp(p[..., 2:4].clamp(max=MAX_LOG_WH)) * anchors[s].view(1, 3, 1, 1, 2)
            pred = torch.cat([xy - wh / 2, xy + wh / 2], dim=-1)
            for b in range(batch):
                gts = gt_boxes[targets[:, 0].long() == b]
                if len(gts):
                    over = _box_iou(pred[b].reshape(-1, 4), gts).max(dim=1).values
                    noobj[b] &= (over <= ignore_iou).view(3, h, w)
        logit_obj = p[..., 4]
        conf = F.binary_cross_entropy_with_logits(logit_obj, obj_t, reduction="none")
        conf = (conf * (obj_t + noobj.to(p.dtype))).sum()
        resp = p[b_idx, a_idx, gj, gi]
        cls_t = F.one_hot(targets[sel, 1].long(), num_classes).to(p.dtype)
        cls = F.binary_cross_entropy_with_logits(resp[:, 5:], cls_t, reduction="sum")
        txy = gxy - torch.stack([gi, gj], dim=1).to(p.dtype)
        twh = torch.log(gt_wh[sel] / anchors[s][a_idx])
        weight = 2.0 - gt_wh[sel].prod(-1) / area
        err = (torch.sigmoid(resp[:, :2]) - txy).pow(2).sum(-1) + (resp[:, 2:4] - twh).pow(2).sum(-1)
        bbox = (weight * err).sum()
        scale_loss = (conf + cls + bbox) / batch
        total = total + scale_loss
        for name, value in (("conf", conf), ("class", cls), ("bbox", bbox)):
            v = float(value.detach()) / batch
            parts[f"output_{s}_{name}"] = v
            sums[name] += v
        parts[f"output_{s}_loss"] = float(scale_loss.detach())
    parts.update(sums)
    parts["loss"] = float(total.detach())
    return total, parts
