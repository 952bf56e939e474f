"""Named detector configurations: which head, how wide, how deep, which default anchors.

A configuration is data only; :func:`perception.detector.model.build_model` turns it into a
network. Anchors are ``(w, h)`` in input pixels at the config's ``input_size``, grouped per
output scale from the coarsest grid (stride 32, 13×13 at 416) to the finest.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Literal

from perception.errors import InputError

HeadKind = Literal["improved", "standard"]

#: The paper's Table 2 (k-means on its paddy data, pixels at 416): 13×13 scale, then 26×26.
PADDY_ANCHORS: tuple[tuple[tuple[float, float], ...], ...] = (
    ((157.0, 183.0), (193.0, 92.0), (331.0, 171.0)),
    ((25.0, 29.0), (69.0, 61.0), (89.0, 123.0)),
)
#: YOLOv3's published COCO anchors (pixels at 416): 13×13, 26×26, 52×52.
COCO_ANCHORS: tuple[tuple[tuple[float, float], ...], ...] = (
    ((116.0, 90.0), (156.0, 198.0), (373.0, 326.0)),
    ((30.0, 61.0), (62.0, 45.0), (59.0, 119.0)),
    ((10.0, 13.0), (16.0, 30.0), (33.0, 23.0)),
)

#: Residual blocks per Darknet-53 stage at depth 1.0 (1+2+8+8+4 = the paper's 23).
DARKNET53_BLOCKS: tuple[int, ...] = (1, 2, 8, 8, 4)
#: Output channels of Darknet-53's stem and five stages at width 1.0.
DARKNET53_WIDTHS: tuple[int, ...] = (32, 64, 128, 256, 512, 1024)


@dataclass(frozen=True)
class DetectorConfig:
    """One named network design.

    Attributes:
        name: registry name (``yolov3-paddy`` ...).
        head: ``improved`` (the paper's 2 scales, one upsample) or ``standard`` (YOLOv3's 3).
        width: channel multiplier applied to every convolution (1.0 = Darknet-53).
        deep_width: channel multiplier for the stride-16 and stride-32 backbone stages and
            the whole head, where the maps are small and channels cost little time on a
            CPU (None: ``width``). The stem and the stride-2/4/8 stages keep ``width``.
        depth: multiplier on the residual blocks per stage (1.0 = 23 blocks).
        input_size: default square input side in pixels (any multiple of 32 works).
        num_classes: number of classes C (the paper: 2).
        anchors: default anchors ``(w, h)`` px at ``input_size``, coarsest scale first.
        xy_scale: how box centres decode (see decode.py): 1.0 YOLOv3's (the paper's), 2.0
            the ``sim`` recipe's, whose neighbouring cells also predict a centre.
    """

    name: str
    head: HeadKind
    width: float = 1.0
    depth: float = 1.0
    input_size: int = 416
    num_classes: int = 2
    anchors: tuple[tuple[tuple[float, float], ...], ...] = field(default=PADDY_ANCHORS)
    xy_scale: float = 1.0
    deep_width: float | None = None

    @property
    def num_scales(self) -> int:
        """Number of output grids (2 for the improved head, 3 for the standard one)."""
        return 2 if self.head == "improved" else 3

    def channels(self, base: int) -> int:
        """Scale a full-width channel count by ``width``, rounded to a multiple of 8 (≥ 8)."""
        return max(8, int(round(base * self.width / 8.0)) * 8)

    def deep_channels(self, base: int) -> int:
        """Like :meth:`channels` at ``deep_width`` (the stride-16/32 stages and the head)."""
        scale = self.width if self.deep_width is None else self.deep_width
        return max(8, int(round(base * scale / 8.0)) * 8)

    def stage_blocks(self) -> tuple[int, ...]:
        """Residual blocks in each of the five backbone stages after the depth multiplier."""
        return tuple(max(1, int(round(n * self.depth))) for n in DARKNET53_BLOCKS)

    def to_dict(self) -> dict:
        """Plain dict (JSON / ``torch.save`` friendly)."""
        data = asdict(self)
        data["anchors"] = [[list(a) for a in scale] for scale in self.anchors]
        return data

    @classmethod
    def from_dict(cls, data: dict, source: str = "config") -> DetectorConfig:
        """Inverse of :meth:`to_dict`; raises :class:`InputError` naming ``source`` if malformed."""
        try:
            anchors = tuple(tuple((float(w), float(h)) for w, h in s) for s in data["anchors"])
            cfg = cls(
                name=str(data["name"]),
                head=str(data["head"]),  # type: ignore[arg-type]
                width=float(data["width"]),
                depth=float(data["depth"]),
                input_size=int(data["input_size"]),
                num_classes=int(data["num_classes"]),
                anchors=anchors,
                xy_scale=float(data.get("xy_scale", 1.0)),  # files before the sim recipe: 1
                deep_width=(None if data.get("deep_width") is None
                            else float(data["deep_width"])),  # files before it: None
            )
        except (KeyError, TypeError, ValueError) as err:
            raise InputError(f"{source}: the detector config is malformed ({err!r}).") from None
        if not 1.0 <= cfg.xy_scale <= 3.0:
            raise InputError(f"{source}: field 'xy_scale' is {cfg.xy_scale}; expected 1.0 to 3.0.")
        if cfg.deep_width is not None and not 0.0 < cfg.deep_width <= 4.0:
            raise InputError(f"{source}: field 'deep_width' is {cfg.deep_width}; expected 0 to 4.")
        if cfg.head not in ("improved", "standard") or len(cfg.anchors) != cfg.num_scales:
            raise InputError(
                f"{source}: the detector config has head {cfg.head!r} with "
                f"{len(cfg.anchors)} anchor groups; expected 'improved' with 2 or 'standard' with 3."
            )
        return cfg


#: Lite width / depth, chosen so that yolov3-paddy-lite runs at >= 30 FPS at 416 on 2 CPU
#: cores and trains on ~2000 images in well under an hour (see bench.py / the model card).
LITE_WIDTH = 0.25
LITE_DEPTH = 0.5
#: yolov3-paddy-lite-wide's ``deep_width`` (×1.5 the lite width there).
WIDE_DEEP_WIDTH = 0.375

CONFIGS: dict[str, DetectorConfig] = {
    "yolov3": DetectorConfig("yolov3", "standard", anchors=COCO_ANCHORS),
    "yolov3-paddy": DetectorConfig("yolov3-paddy", "improved"),
    "yolov3-paddy-lite": DetectorConfig(
        "yolov3-paddy-lite", "improved", width=LITE_WIDTH, depth=LITE_DEPTH
    ),
    # The capacity lever: ×1.5 channels where the maps are 1/16 and 1/32 of the input, about
    # 1.2× the lite model's time (the high-resolution stages set a CPU's time, not FLOPs).
    "yolov3-paddy-lite-wide": DetectorConfig(
        "yolov3-paddy-lite-wide", "improved", width=LITE_WIDTH, depth=LITE_DEPTH,
        deep_width=WIDE_DEEP_WIDTH,
    ),
    "yolov3-lite": DetectorConfig(
        "yolov3-lite", "standard", width=LITE_WIDTH, depth=LITE_DEPTH, anchors=COCO_ANCHORS
    ),
}
DEFAULT_CONFIG = "yolov3-paddy-lite"


def get_config(name: str) -> DetectorConfig:
    """Look a config up by name; an unknown name is an :class:`InputError` listing the choices."""
    try:
        return CONFIGS[name]
    except KeyError:
        raise InputError(
            f"unknown detector config {name!r}; choose one of {', '.join(sorted(CONFIGS))}."
        ) from None
