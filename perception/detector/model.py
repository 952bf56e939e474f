"""The YOLOv3 network: Darknet-53 backbone + a head, with its anchors as a buffer.

``YOLOv3.forward`` returns raw maps (see heads.py); :mod:`perception.detector.decode`
turns them into boxes. Anchors are stored in input pixels at ``input_size`` (the input's
width) and scale with the actual input width at decode time.
"""

from __future__ import annotations

import torch
from torch import nn

from perception.detector.backbone import ConvBNLeaky, Darknet53, count_residual_blocks
from perception.detector.configs import DetectorConfig, get_config
from perception.detector.decode import decode
from perception.detector.heads import build_head


class YOLOv3(nn.Module):
    """Backbone + head for one :class:`DetectorConfig`.

    Attributes:
        config: the design (head, width, depth, classes, default input size).
        input_size: default input width (px); the anchors refer to this width.
        input_height: default input height (px): ``input_size`` for a square input, less
            for a 4:3 one (see input_size.py).
        anchors: buffer ``(num_scales, 3, 2)`` — anchor ``(w, h)`` px at ``input_size``.
        strides: output strides, coarsest first (``(32, 16)`` or ``(32, 16, 8)``).
    """

    def __init__(
        self, config: DetectorConfig, anchors: torch.Tensor | None = None,
        input_size: int | None = None, input_height: int | None = None,
    ) -> None:
        super().__init__()
        self.config = config
        self.input_size = int(input_size or config.input_size)
        self.input_height = int(input_height or self.input_size)
        if self.input_size % 32 or self.input_height % 32:
            raise ValueError("input size must be a multiple of 32, got "
                             f"{self.input_size}x{self.input_height}")
        self.backbone = Darknet53(config)
        self.head = build_head(config, self.backbone.out_channels)
        if anchors is None:
            anchors = torch.tensor(config.anchors, dtype=torch.float32)
        if tuple(anchors.shape) != (config.num_scales, 3, 2):
            raise ValueError(f"anchors must be ({config.num_scales}, 3, 2), got {tuple(anchors.shape)}")
        self.register_buffer("anchors", anchors.float().clone())
        self.strides: tuple[int, ...] = (32, 16, 8)[: config.num_scales]

    @property
    def num_classes(self) -> int:
        """C, the number of classes."""
        return self.config.num_classes

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        """``(B, 3, S, S)`` RGB in [0, 1] → raw maps ``(B, 3·(5+C), S/stride, S/stride)``."""
        return self.head(self.backbone(x))

    @property
    def input_wh(self) -> tuple[int, int]:
        """The default input ``(width, height)`` in px."""
        return self.input_size, self.input_height

    def predict(self, x: torch.Tensor) -> torch.Tensor:
        """``(B, 3, H, W)`` → decoded ``(B, N, 5 + C)`` (see :func:`decode.decode`)."""
        return decode(self(x), self.anchors, self.strides, self.num_classes,
                      self.config.xy_scale)

    def residual_blocks(self) -> int:
        """Residual blocks in the backbone (23 at depth 1.0)."""
        return count_residual_blocks(self.backbone)

    def grids(self, size: int) -> list[int]:
        """Output grid sides for a square input of ``size`` px (e.g. ``[13, 26]`` at 416);
        for a ``W × H`` input pass each side."""
        return [size // s for s in self.strides]

    def fuse(self) -> YOLOv3:
        """Fold every BatchNorm into its convolution, in place, for faster inference.

        Only valid in eval mode; the fused model cannot be trained or saved as weights.
        """
        for module in self.modules():
            if isinstance(module, ConvBNLeaky) and isinstance(module[1], nn.BatchNorm2d):
                conv, bn = module[0], module[1]
                fused = nn.Conv2d(
                    conv.in_channels, conv.out_channels, conv.kernel_size, conv.stride,
                    conv.padding, bias=True,
                )
                scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
                with torch.no_grad():
                    fused.weight.copy_(conv.weight * scale.view(-1, 1, 1, 1))
                    fused.bias.copy_(bn.bias - bn.running_mean * scale)
                module[0] = fused
                module[1] = nn.Identity()
        self.fused = True
        return self


def build_model(
    config: str | DetectorConfig, anchors: torch.Tensor | None = None, input_size: int | None = None,
    input_height: int | None = None,
) -> YOLOv3:
    """A freshly initialised network for a config name or object.

    ``anchors`` ``(S, 3, 2)`` px at ``input_size`` (the input width) replace the config's
    defaults; when only ``input_size`` is given, the config's anchors are rescaled to it.
    ``input_height`` defaults to ``input_size`` (square).
    """
    cfg = get_config(config) if isinstance(config, str) else config
    if anchors is None and input_size is not None:
        anchors = torch.tensor(cfg.anchors, dtype=torch.float32) * (input_size / cfg.input_size)
    return YOLOv3(cfg, anchors, input_size, input_height)
