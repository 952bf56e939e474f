"""Which predictions answer for which ground truth: the ``sim`` recipe's positives.

The paper (YOLOv3) makes one prediction responsible for each ground truth: the anchor of
best shape IoU over all scales, at the cell holding the box centre. With a few thousand
small objects that is few positives per image, and the box head learns slowly. Here (as in
YOLOv5, whose rule this follows) a ground truth is given to

* every anchor, on every scale, whose shape fits it: ``max(w/aw, aw/w, h/ah, ah/h) <
  anchor_ratio`` (4 by default) — plus the best-IoU anchor whatever its ratio, so that no
  object goes without a positive;
* at the cell holding its centre and, with ``neighbours``, the two adjacent cells nearest
  the centre (left or right, up or down), whose centres are within 1.5 cells of it; the
  decode's ``xy_scale = 2`` lets those cells reach it.

``single`` reproduces the paper's choice (one anchor, one cell), for ablations.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch


@dataclass(frozen=True)
class Positives:
    """The positives of one scale, one row each (P rows).

    Attributes:
        batch: ``(P,)`` image index. anchor: ``(P,)`` anchor index 0–2 within the scale.
        gj, gi: ``(P,)`` cell row and column.
        target: ``(P,)`` index of the ground-truth row in the batch's targets.
        offset: ``(P, 2)`` the box centre relative to the cell's top-left corner, in cells
            (in [0, 1) at the centre cell; down to −0.5 or up to 1.5 at a neighbour).
        wh: ``(P, 2)`` the box size in cells. anchor_wh: ``(P, 2)`` the anchor's, in cells.
    """

    batch: torch.Tensor
    anchor: torch.Tensor
    gj: torch.Tensor
    gi: torch.Tensor
    target: torch.Tensor
    offset: torch.Tensor
    wh: torch.Tensor
    anchor_wh: torch.Tensor


def _shape_iou(wh: torch.Tensor, anchors: torch.Tensor) -> torch.Tensor:
    inter = torch.min(wh[:, None], anchors[None]).prod(-1)
    return inter / (wh.prod(-1)[:, None] + anchors.prod(-1)[None] - inter).clamp(min=1e-9)


def assign(
    targets: torch.Tensor,
    anchors: torch.Tensor,
    strides: tuple[int, ...],
    grids: list[tuple[int, int]],
    mode: str = "multi",
    anchor_ratio: float = 4.0,
    neighbours: bool = True,
) -> list[Positives]:
    """Positives per scale.

    Args:
        targets: ``(M, 6)`` rows ``batch_index, class, x1, y1, x2, y2`` in input pixels.
        anchors: ``(S, 3, 2)`` anchor sizes in input pixels.
        strides: input pixels per cell for each scale; grids: ``(H, W)`` per scale.
        mode: ``multi`` (every fitting anchor) or ``single`` (the paper's best anchor).
        anchor_ratio: the largest side ratio at which an anchor fits (``multi``).
        neighbours: also the two adjacent cells nearest the centre (``multi``).
    """
    xyxy = targets[:, 2:6]
    wh_px = (xyxy[:, 2:] - xyxy[:, :2]).clamp(min=1e-3)
    xy_px = (xyxy[:, :2] + xyxy[:, 2:]) / 2
    flat = anchors.reshape(-1, 2)
    best = _shape_iou(wh_px, flat).argmax(1) if len(targets) else targets[:, 0].long()
    out = []
    for s, (stride, (h, w)) in enumerate(zip(strides, grids, strict=True)):
        anc = anchors[s]
        if mode == "single":
            t_idx = torch.nonzero((best // 3) == s).flatten()
            a_idx = best[t_idx] % 3
        else:
            ratio = wh_px[:, None] / anc[None]
            worst = torch.max(ratio, 1.0 / ratio).amax(-1)  # (M, 3)
            fits = worst < anchor_ratio
            fits |= (best[:, None] == torch.arange(3, device=best.device) + 3 * s)
            t_idx, a_idx = torch.nonzero(fits, as_tuple=True)
        gxy = xy_px[t_idx] / stride
        centre = gxy.floor()
        cells = [centre]
        if mode != "single" and neighbours:
            frac = gxy - centre
            for axis in (0, 1):
                shift = torch.zeros_like(gxy)
                shift[:, axis] = torch.where(frac[:, axis] < 0.5, -1.0, 1.0)
                cells.append(centre + shift)
        cell = torch.cat(cells)  # (K·P, 2): the centre cells, then each neighbour set
        row = torch.arange(len(gxy), device=gxy.device).repeat(len(cells))
        inside = (cell >= 0).all(1) & (cell[:, 0] < w) & (cell[:, 1] < h)
        inside[:len(gxy)] = True  # the centre cell always (clamped at the border below)
        row, c_all = row[inside], cell[inside]
        t_all, a_all, xy_all = t_idx[row], a_idx[row], gxy[row]
        gi = c_all[:, 0].long().clamp(0, w - 1)
        gj = c_all[:, 1].long().clamp(0, h - 1)
        out.append(Positives(
            batch=targets[t_all, 0].long(), anchor=a_all, gj=gj, gi=gi, target=t_all,
            offset=xy_all - torch.stack([gi, gj], 1).to(xy_all.dtype),
            wh=wh_px[t_all] / stride, anchor_wh=anc[a_all] / stride))
    return out
