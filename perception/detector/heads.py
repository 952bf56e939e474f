"""Detection heads: the paper's improved two-scale head and YOLOv3's standard three-scale one.

Both take the backbone's stride-8/16/32 features and return raw prediction maps, coarsest
first, each ``(B, A·(5 + C), H, W)`` with A = 3 anchors per cell and, per anchor, the
channels ``tx, ty, tw, th, objectness, class_0 … class_{C-1}`` (logits; decode.py turns
them into boxes).
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from perception.detector.backbone import ConvBNLeaky
from perception.detector.configs import DetectorConfig

ANCHORS_PER_SCALE = 3


def _predictor(c_in: int, num_classes: int) -> nn.Conv2d:
    """The final 1×1 convolution (with bias) to ``3 × (5 + C)`` channels."""
    conv = nn.Conv2d(c_in, ANCHORS_PER_SCALE * (5 + num_classes), 1)
    with torch.no_grad():  # start with few confident boxes: objectness ≈ 0.01
        conv.bias.view(ANCHORS_PER_SCALE, -1)[:, 4] = -4.6
    return conv


def _up_cat(x: torch.Tensor, skip: torch.Tensor) -> torch.Tensor:
    """Nearest ×2 upsample of ``x`` and channel concatenation with ``skip``."""
    return torch.cat([F.interpolate(x, scale_factor=2.0, mode="nearest"), skip], dim=1)


class ImprovedHead(nn.Module):
    """The paper's head: 3 boxes per cell at 2 scales (13×13 and 26×26 at 416), one upsample.

    13×13: 1×1 reduce → 3×3 → predictor. The reduced map (two layers before the output)
    goes through a 1×1, is upsampled ×2 once and concatenated with the 26×26 backbone
    features, then a 1×1 and a 3×3 convolution feed the 26×26 predictor. Its convolutions
    are half as wide as YOLOv3's detection blocks (256/512 at 13×13, 128/256 at 26×26, at
    width 1.0): with two classes the head need not be wide, and the backbone already costs
    about three quarters of standard YOLOv3's time, so a wide head would eat the speed-up.
    """

    def __init__(self, config: DetectorConfig, in_channels: tuple[int, int, int]) -> None:
        super().__init__()
        _, c16, c32 = in_channels
        ch, nc = config.deep_channels, config.num_classes
        self.reduce32 = ConvBNLeaky(c32, ch(256), 1)
        self.conv32 = ConvBNLeaky(ch(256), ch(512), 3)
        self.pred32 = _predictor(ch(512), nc)
        self.lateral = ConvBNLeaky(ch(256), ch(128), 1)
        self.reduce16 = ConvBNLeaky(ch(128) + c16, ch(128), 1)
        self.conv16 = ConvBNLeaky(ch(128), ch(256), 3)
        self.pred16 = _predictor(ch(256), nc)
        self._concat = {"reduce16.0": (ch(128), c16)}

    def concat_inputs(self) -> dict[str, tuple[int, ...]]:
        """``{conv name: channels of each part}`` for convs that read a concatenation."""
        return dict(self._concat)

    def forward(self, feats: tuple[torch.Tensor, torch.Tensor, torch.Tensor]) -> list[torch.Tensor]:
        """Backbone features (strides 8, 16, 32) → ``[13×13 map, 26×26 map]`` (at 416)."""
        _, f16, f32 = feats
        r32 = self.reduce32(f32)
        out32 = self.pred32(self.conv32(r32))
        x = _up_cat(self.lateral(r32), f16)
        out16 = self.pred16(self.conv16(self.reduce16(x)))
        return [out32, out16]


class _DetectionBlock(nn.Module):
    """YOLOv3's five alternating 1×1 / 3×3 convolutions, then a 3×3 and the predictor."""

    def __init__(self, c_in: int, c_mid: int, num_classes: int) -> None:
        super().__init__()
        self.body = nn.Sequential(
            ConvBNLeaky(c_in, c_mid, 1),
            ConvBNLeaky(c_mid, c_mid * 2, 3),
            ConvBNLeaky(c_mid * 2, c_mid, 1),
            ConvBNLeaky(c_mid, c_mid * 2, 3),
            ConvBNLeaky(c_mid * 2, c_mid, 1),
        )
        self.out = nn.Sequential(ConvBNLeaky(c_mid, c_mid * 2, 3), _predictor(c_mid * 2, num_classes))

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Returns ``(route features for the next scale, raw prediction map)``."""
        route = self.body(x)
        return route, self.out(route)


class StandardHead(nn.Module):
    """YOLOv3's head: 3 scales (13/26/52 at 416), two upsamples, 9 anchors."""

    def __init__(self, config: DetectorConfig, in_channels: tuple[int, int, int]) -> None:
        super().__init__()
        c8, c16, c32 = in_channels
        ch, nc = config.deep_channels, config.num_classes
        self.block32 = _DetectionBlock(c32, ch(512), nc)
        self.lateral16 = ConvBNLeaky(ch(512), ch(256), 1)
        self.block16 = _DetectionBlock(ch(256) + c16, ch(256), nc)
        self.lateral8 = ConvBNLeaky(ch(256), ch(128), 1)
        self.block8 = _DetectionBlock(ch(128) + c8, ch(128), nc)
        self._concat = {"block16.body.0.0": (ch(256), c16), "block8.body.0.0": (ch(128), c8)}

    def concat_inputs(self) -> dict[str, tuple[int, ...]]:
        """``{conv name: channels of each part}`` for convs that read a concatenation."""
        return dict(self._concat)

    def forward(self, feats: tuple[torch.Tensor, torch.Tensor, torch.Tensor]) -> list[torch.Tensor]:
        """Backbone features (strides 8, 16, 32) → ``[13×13, 26×26, 52×52 maps]`` (at 416)."""
        f8, f16, f32 = feats
        r32, out32 = self.block32(f32)
        r16, out16 = self.block16(_up_cat(self.lateral16(r32), f16))
        _, out8 = self.block8(_up_cat(self.lateral8(r16), f8))
        return [out32, out16, out8]


def build_head(config: DetectorConfig, in_channels: tuple[int, int, int]) -> nn.Module:
    """The head named by ``config.head``."""
    cls = ImprovedHead if config.head == "improved" else StandardHead
    return cls(config, in_channels)
