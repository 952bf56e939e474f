"""Start a wider network from a narrower one's weights, computing the same function.

``perception train --config yolov3-paddy-lite-wide --init yolov3-paddy-lite.pt`` uses this:
a wider model trained from scratch on 2 CPU cores would need the many hours the narrow one
already had. Each convolution of the wide model keeps the narrow one's filters as its first
output channels and reads the narrow inputs where they were. Its extra filters keep their
fresh random initialisation, and every old filter's weights on the extra inputs are zero.
So at the start the extra channels are computed but nothing reads them: the wide model's
outputs equal the narrow one's exactly (train or eval mode; BatchNorm statistics of the old
channels are unchanged). The first gradient steps then grow the zero weights, and the new
capacity comes into use without first undoing what the narrow model learnt. (This is the
zero-init variant of Net2WiderNet, Chen et al. 2016: it needs no duplicated units and no
noise to break their symmetry.)

Where a convolution reads a channel concatenation (the head's upsampled map beside the
backbone's features), each part's old channels are found at that part's offset; the heads
say where their concatenations are (``concat_inputs``).
"""

from __future__ import annotations

import torch
from torch import nn


def _input_index(old_parts: tuple[int, ...], new_parts: tuple[int, ...]) -> torch.Tensor:
    """Indices, among the wide input's channels, of the narrow input's channels in order."""
    index, offset = [], 0
    for old, new in zip(old_parts, new_parts, strict=True):
        index.append(torch.arange(old) + offset)
        offset += new
    return torch.cat(index)


def _concat_parts(model: nn.Module) -> dict[str, tuple[int, ...]]:
    """``{conv name: channels of each concatenated part}`` over the model's head."""
    head = getattr(model, "head", None)
    parts = head.concat_inputs() if hasattr(head, "concat_inputs") else {}
    return {f"head.{name}": sizes for name, sizes in parts.items()}


def is_wider(model: nn.Module, source: nn.Module) -> bool:
    """True when ``model`` is ``source``'s layout (head, depth, classes) with more channels
    somewhere: the case :func:`widen_into` is for."""
    a, b = model.config, source.config
    same = (a.head, a.depth, a.num_classes) == (b.head, b.depth, b.num_classes)
    own, src = list(model.parameters()), list(source.parameters())
    return (same and len(own) == len(src)
            and any(p.shape != q.shape for p, q in zip(own, src, strict=True)))


def widen_into(model: nn.Module, source: nn.Module) -> int:
    """Copy ``source``'s convolutions and BatchNorms into the same-named, wider ones of
    ``model`` so that ``model`` computes ``source``'s function; returns how many modules.

    Modules whose shapes already match are copied as they are. A module is widened only
    when each of its channel counts is at least the source's and its kernel and stride are
    the same; a biased convolution (a predictor) must keep its output channels, since they
    are laid out per anchor and class. Anything else is left at its initialisation.
    """
    own_parts, src_parts = _concat_parts(model), _concat_parts(source)
    src_modules = dict(source.named_modules())
    done = 0
    with torch.no_grad():
        for name, mod in model.named_modules():
            src = src_modules.get(name)
            if isinstance(mod, nn.Conv2d) and isinstance(src, nn.Conv2d):
                done += _widen_conv(mod, src, own_parts.get(name), src_parts.get(name))
            elif isinstance(mod, nn.BatchNorm2d) and isinstance(src, nn.BatchNorm2d):
                done += _widen_bn(mod, src)
    return done


def _widen_conv(mod: nn.Conv2d, src: nn.Conv2d, own_parts: tuple[int, ...] | None,
                src_parts: tuple[int, ...] | None) -> int:
    """Function-preserving copy of one convolution; 0 when it does not fit."""
    if (mod.kernel_size != src.kernel_size or mod.stride != src.stride
            or mod.groups != 1 or src.groups != 1
            or mod.out_channels < src.out_channels or mod.in_channels < src.in_channels
            or (mod.bias is None) != (src.bias is None)
            or (mod.bias is not None and mod.out_channels != src.out_channels)):
        return 0
    if own_parts is not None and src_parts is not None and len(own_parts) == len(src_parts):
        if any(o < s for o, s in zip(own_parts, src_parts, strict=True)):
            return 0
        in_index = _input_index(src_parts, own_parts)
    else:
        in_index = torch.arange(src.in_channels)
    n_out = src.out_channels
    mod.weight[:n_out] = 0.0  # old filters ignore the new inputs...
    mod.weight[:n_out, in_index] = src.weight  # ...and read the old ones where they now are
    if mod.bias is not None:
        mod.bias.copy_(src.bias)
    return 1


def _widen_bn(mod: nn.BatchNorm2d, src: nn.BatchNorm2d) -> int:
    """Copy a BatchNorm's affine parameters and running statistics into its first channels."""
    n = src.num_features
    if mod.num_features < n:
        return 0
    for attr in ("weight", "bias", "running_mean", "running_var"):
        getattr(mod, attr)[:n] = getattr(src, attr)
    mod.num_batches_tracked.copy_(src.num_batches_tracked)
    return 1
