"""Multi-scale training: each batch resized to one of a few input sizes around the base.

The network is fully convolutional and its anchors are input pixels, so a batch at
1.25× the base input trains it on objects 1.25× larger on a grid 1.25× finer, the way a
closer object looks. Sizes stay multiples of the coarsest stride (32 px) per axis; the
boxes scale with each axis's actual ratio. Validation stays at the base input.
"""

from __future__ import annotations

import torch
from torch.nn import functional as F

STRIDE = 32
DEFAULT_SCALES = (0.75, 1.0, 1.25)  # 512×384 → 384×288, 512×384, 640×480


def scaled_size(height: int, width: int, scale: float) -> tuple[int, int]:
    """(height, width) × ``scale``, each rounded to a multiple of 32 px (at least 32)."""
    return (max(STRIDE, int(round(height * scale / STRIDE)) * STRIDE),
            max(STRIDE, int(round(width * scale / STRIDE)) * STRIDE))


def rescale_batch(images: torch.Tensor, targets: torch.Tensor, scale: float
                  ) -> tuple[torch.Tensor, torch.Tensor]:
    """A batch ``(B, 3, H, W)`` with its targets ``(M, 6)`` (batch index, class, x1, y1,
    x2, y2 in input pixels) at ``scale`` (bilinear; the same tensors at scale 1)."""
    h, w = images.shape[-2:]
    nh, nw = scaled_size(h, w, scale)
    if (nh, nw) == (h, w):
        return images, targets
    out = F.interpolate(images, size=(nh, nw), mode="bilinear", align_corners=False)
    boxes = targets.clone()
    boxes[:, [2, 4]] *= nw / w
    boxes[:, [3, 5]] *= nh / h
    return out, boxes


class MultiScale:
    """Draws each training batch's scale from ``scales`` with a seeded generator (one per
    epoch, so that a resumed run draws the same sizes)."""

    def __init__(self, scales: tuple[float, ...], seed: int) -> None:
        if not scales or any(not s > 0 for s in scales):
            raise ValueError(f"multi-scale: scales must be positive, got {scales!r}")
        self.scales = tuple(float(s) for s in scales)
        self.gen = torch.Generator().manual_seed(int(seed))

    def __call__(self, images: torch.Tensor, targets: torch.Tensor
                 ) -> tuple[torch.Tensor, torch.Tensor]:
        k = int(torch.randint(len(self.scales), (1,), generator=self.gen))
        return rescale_batch(images, targets, self.scales[k])
