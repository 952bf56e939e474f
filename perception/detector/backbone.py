"""Darknet-53: Conv-BN-LeakyReLU layers and five residual stages (1, 2, 8, 8, 4 blocks).

At width 1.0 and depth 1.0 this is the paper's feature extractor with 23 residual blocks.
The backbone returns the features at strides 8, 16 and 32 (52×52, 26×26, 13×13 for a
416×416 input); the heads pick what they need.
"""

from __future__ import annotations

import torch
from torch import nn

from perception.detector.configs import DARKNET53_WIDTHS, DetectorConfig


class ConvBNLeaky(nn.Sequential):
    """Convolution (no bias) → BatchNorm → LeakyReLU(0.1), 'same' padding.

    Shapes: ``(B, c_in, H, W)`` → ``(B, c_out, H / stride, W / stride)``.
    """

    def __init__(self, c_in: int, c_out: int, kernel: int = 1, stride: int = 1) -> None:
        super().__init__(
            nn.Conv2d(c_in, c_out, kernel, stride, padding=kernel // 2, bias=False),
            nn.BatchNorm2d(c_out, momentum=0.03, eps=1e-4),
            nn.LeakyReLU(0.1, inplace=True),
        )


class Residual(nn.Module):
    """Darknet residual block: 1×1 to half the channels, 3×3 back, plus the input."""

    def __init__(self, channels: int) -> None:
        super().__init__()
        hidden = max(8, channels // 2)
        self.reduce = ConvBNLeaky(channels, hidden, 1)
        self.expand = ConvBNLeaky(hidden, channels, 3)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``(B, C, H, W)`` → ``(B, C, H, W)``."""
        return x + self.expand(self.reduce(x))


class Stage(nn.Sequential):
    """A stride-2 3×3 downsampling convolution followed by ``blocks`` residual blocks."""

    def __init__(self, c_in: int, c_out: int, blocks: int) -> None:
        super().__init__(ConvBNLeaky(c_in, c_out, 3, stride=2), *(Residual(c_out) for _ in range(blocks)))


class Darknet53(nn.Module):
    """The backbone, scaled by the config's width and depth multipliers.

    Attributes:
        out_channels: channels of the stride-8, stride-16 and stride-32 features.
    """

    def __init__(self, config: DetectorConfig) -> None:
        super().__init__()
        # the stride-16 and stride-32 stages (the last two) take the config's deep width
        widths = ([config.channels(c) for c in DARKNET53_WIDTHS[:4]]
                  + [config.deep_channels(c) for c in DARKNET53_WIDTHS[4:]])
        blocks = config.stage_blocks()
        self.stem = ConvBNLeaky(3, widths[0], 3)
        self.stages = nn.ModuleList(
            Stage(widths[i], widths[i + 1], blocks[i]) for i in range(len(blocks))
        )
        self.out_channels: tuple[int, int, int] = (widths[3], widths[4], widths[5])

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``(B, 3, S, S)`` in [0, 1] → features at strides 8, 16, 32 (S divisible by 32)."""
        x = self.stem(x)
        feats = []
        for stage in self.stages:
            x = stage(x)
            feats.append(x)
        return feats[2], feats[3], feats[4]


def count_residual_blocks(module: nn.Module) -> int:
    """Number of :class:`Residual` blocks inside ``module`` (23 for full Darknet-53)."""
    return sum(1 for m in module.modules() if isinstance(m, Residual))
