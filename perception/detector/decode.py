"""Turn raw prediction maps into boxes (torch, so ONNX export can include it).

For a cell ``(cx, cy)`` of a grid with stride ``s`` and anchor ``(aw, ah)``:
``x = (k·σ(tx) − (k − 1)/2 + cx)·s`` (likewise y), ``w = aw·exp(tw)``, ``h = ah·exp(th)``,
objectness ``σ(to)`` and independent class probabilities ``σ(tc)`` (no softmax).

``k`` is the config's ``xy_scale``: 1 gives YOLOv3's ``σ(tx) + cx`` (the paper's, a centre
strictly inside its cell); 2 (YOLOv4's "scale_x_y") lets a cell reach centres up to half a
cell beyond its borders, which the ``sim`` recipe needs because it also makes the
neighbouring cells nearest a centre responsible for it.
"""

from __future__ import annotations

import torch

MAX_LOG_WH = 8.0  # clamp on tw, th so that exp() cannot overflow on an untrained net


def split_maps(raw: torch.Tensor, num_classes: int) -> torch.Tensor:
    """``(B, 3·(5+C), H, W)`` → ``(B, 3, H, W, 5+C)`` (a view-free permute + contiguous)."""
    b, _, h, w = raw.shape
    return raw.view(b, 3, 5 + num_classes, h, w).permute(0, 1, 3, 4, 2).contiguous()


def cell_grid(h: int, w: int, device: torch.device | None = None) -> torch.Tensor:
    """``(1, 1, H, W, 2)`` cell offsets ``(cx, cy)``."""
    ys, xs = torch.meshgrid(
        torch.arange(h, device=device, dtype=torch.float32),
        torch.arange(w, device=device, dtype=torch.float32),
        indexing="ij",
    )
    return torch.stack([xs, ys], dim=-1).view(1, 1, h, w, 2)


def cell_offsets(txy: torch.Tensor, xy_scale: float = 1.0) -> torch.Tensor:
    """Raw ``tx, ty`` → the centre's offset from its cell's corner, in cells."""
    if xy_scale == 1.0:
        return torch.sigmoid(txy)
    return torch.sigmoid(txy) * xy_scale - (xy_scale - 1.0) / 2.0


def decode(
    maps: list[torch.Tensor], anchors: torch.Tensor, strides: tuple[int, ...], num_classes: int,
    xy_scale: float = 1.0,
) -> torch.Tensor:
    """Raw maps (coarsest first) → ``(B, N, 5 + C)`` rows ``x1, y1, x2, y2, obj, p_0 … p_{C-1}``.

    Args:
        maps: per scale ``(B, 3·(5+C), H, W)`` logits.
        anchors: ``(S, 3, 2)`` anchor sizes in pixels of this input.
        strides: per scale input pixels per cell (32, 16[, 8]).
        num_classes: C.
        xy_scale: the centre's scale ``k`` (see the module docstring).

    Boxes are in network-input pixels; N = Σ 3·H·W.
    """
    out = []
    for raw, anc, stride in zip(maps, anchors, strides, strict=True):
        p = split_maps(raw, num_classes)
        b, _, h, w, _ = p.shape
        xy = (cell_offsets(p[..., :2], xy_scale) + cell_grid(h, w, raw.device)) * float(stride)
        wh = torch.exp(p[..., 2:4].clamp(max=MAX_LOG_WH)) * anc.view(1, 3, 1, 1, 2)
        conf = torch.sigmoid(p[..., 4:])
        boxes = torch.cat([xy - wh / 2, xy + wh / 2, conf], dim=-1)
        out.append(boxes.view(b, -1, 5 + num_classes))
    return torch.cat(out, dim=1)
