"""Count multiply-accumulates of a network's convolutions with forward hooks.

GFLOPs are reported as 2 × MACs / 1e9 (Darknet's "BFLOPs" convention: one multiply and one
add per weight per output pixel). Only convolutions count; BN, activations, upsampling and
concatenation are a rounding error next to them.
"""

from __future__ import annotations

import torch
from torch import nn

from perception.detector.input_size import as_wh


def conv_macs(model: nn.Module, size: int | tuple[int, int]) -> int:
    """Multiply-accumulates of all ``nn.Conv2d`` layers for one ``(1, 3, H, W)`` input
    (``size`` a square's side or ``(W, H)``)."""
    total = 0

    def hook(module: nn.Conv2d, _inputs: tuple, output: torch.Tensor) -> None:
        nonlocal total
        kh, kw = module.kernel_size
        per_pixel = (module.in_channels // module.groups) * kh * kw
        total += int(output[0].numel()) * per_pixel

    width, height = as_wh(size)
    handles = [m.register_forward_hook(hook) for m in model.modules() if isinstance(m, nn.Conv2d)]
    was_training = model.training
    model.eval()
    try:
        with torch.inference_mode():
            model(torch.zeros(1, 3, height, width))
    finally:
        for h in handles:
            h.remove()
        model.train(was_training)
    return total


def gflops(model: nn.Module, size: int | tuple[int, int]) -> float:
    """``2 × conv_macs / 1e9`` for an input of ``size`` (a square's side or ``(W, H)``)."""
    return 2.0 * conv_macs(model, size) / 1e9
