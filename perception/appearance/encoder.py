"""The appearance encoder: a small CNN, crop (128 × 64 px) → 128-D unit descriptor.

Weights files are a plain dict ``{"format", "version", "config", "state_dict"}`` saved with
``torch.save`` and loaded with ``torch.load(weights_only=True)`` — no pickled code runs.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from perception.appearance.crops import resize_crops as resize_crops  # its old home
from perception.errors import InputError
from perception.fileio import atomic_path

WEIGHTS_FORMAT = "paddysim-appearance-encoder"
WEIGHTS_VERSION = 1
DEFAULT_CONFIG: dict[str, Any] = {
    "input_hw": [128, 64],
    "dim": 128,
    "widths": [32, 64, 128],
    "mean": [0.485, 0.456, 0.406],
    "std": [0.229, 0.224, 0.225],
}


def _stem_stride(config: dict[str, Any]) -> int:
    """The optional ``stem_stride`` of an encoder config (1 where absent: files written
    before it existed); InputError unless 1 or 2."""
    value = config.get("stem_stride", 1)
    if value not in (1, 2) or isinstance(value, bool):
        raise InputError(f"encoder config field 'stem_stride' must be 1 or 2, got {value!r}.")
    return int(value)


def _block(cin: int, cout: int, stride: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, stride, 1, bias=False),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
        nn.Conv2d(cout, cout, 3, 1, 1, bias=False),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
    )


class EncoderNet(nn.Module):
    """Conv stem, three stride-2 stages, global average pooling, linear 128-D head.

    Input ``(B, 3, H, W)`` float normalised RGB; output ``(B, dim)`` L2-normalised.
    ``stem_stride`` 2 halves the stem's output (a quarter of the network's work at the
    widths ``[16, 32, 64]``-class sizes a fast encoder uses); 1 is the reference layout.
    """

    def __init__(self, widths: list[int], dim: int, stem_stride: int = 1) -> None:
        super().__init__()
        layers: list[nn.Module] = [_block(3, widths[0], stem_stride)]
        for cin, cout in zip(widths[:-1], widths[1:], strict=True):
            layers.append(_block(cin, cout, 2))
        layers.append(_block(widths[-1], widths[-1], 2))
        self.features = nn.Sequential(*layers)
        self.head = nn.Sequential(nn.Linear(widths[-1], dim), nn.BatchNorm1d(dim))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        f = self.features(x).mean(dim=(2, 3))
        return nn.functional.normalize(self.head(f), dim=1)


class AppearanceEncoder:
    """Batched descriptors of all boxes of a frame.

    Args:
        net: the network; config: its configuration (``DEFAULT_CONFIG`` keys).
        threads: if given, ``torch.set_num_threads(threads)`` (process-wide).
    """

    def __init__(self, net: EncoderNet, config: dict[str, Any], threads: int | None = None) -> None:
        self.net = net.eval()
        self.config = dict(config)
        if threads is not None:
            torch.set_num_threads(int(threads))
        self._mean = torch.tensor(config["mean"], dtype=torch.float32).view(1, 3, 1, 1)
        self._std = torch.tensor(config["std"], dtype=torch.float32).view(1, 3, 1, 1)

    @classmethod
    def new(cls, config: dict[str, Any] | None = None, seed: int = 0) -> AppearanceEncoder:
        """An untrained encoder (deterministic initialisation from ``seed``)."""
        cfg = {**DEFAULT_CONFIG, **(config or {})}
        torch.manual_seed(seed)
        return cls(EncoderNet(list(cfg["widths"]), int(cfg["dim"]), _stem_stride(cfg)), cfg)

    @property
    def dim(self) -> int:
        return int(self.config["dim"])

    def preprocess(self, crops: np.ndarray) -> torch.Tensor:
        """``(B, H, W, 3)`` uint8 RGB crops at the input size → normalised ``(B, 3, H, W)``."""
        x = torch.from_numpy(np.ascontiguousarray(crops)).permute(0, 3, 1, 2).float() / 255.0
        return (x - self._mean) / self._std

    def resize_crops(self, image_rgb: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        """``(N, H, W, 3)`` uint8 crops of ``boxes`` (see :func:`resize_crops`)."""
        return resize_crops(image_rgb, boxes, self.config["input_hw"])

    def embed(self, crops: np.ndarray) -> np.ndarray:
        """``(B, dim)`` float32 descriptors of resized crops ``(B, H, W, 3)`` uint8."""
        if len(crops) == 0:
            return np.zeros((0, self.dim), dtype=np.float32)
        with torch.inference_mode():
            return self.net(self.preprocess(crops)).numpy().astype(np.float32)

    def __call__(self, image_rgb: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        """``(N, dim)`` float32 unit descriptors of ``boxes`` (N, 4) x1, y1, x2, y2 px in
        ``image_rgb`` (H, W, 3) uint8, all crops in one batch."""
        image = np.asarray(image_rgb)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ValueError(f"image must be HxWx3 uint8, got {image.shape} {image.dtype}")
        boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
        return self.embed(self.resize_crops(image, boxes))

    def save(self, path: str | os.PathLike) -> None:
        """Write weights and configuration (temporary file, then rename)."""
        payload = {
            "format": WEIGHTS_FORMAT,
            "version": WEIGHTS_VERSION,
            "config": self.config,
            "state_dict": self.net.state_dict(),
        }
        with atomic_path(path) as tmp:
            torch.save(payload, tmp)

    @classmethod
    def from_weights(cls, path: str | os.PathLike, threads: int | None = None) -> AppearanceEncoder:
        """Load a weights file written by :meth:`save`.

        Raises:
            InputError: missing, unreadable, unsafe or foreign file, or weights that do not
                fit the configuration stored with them.
        """
        path = Path(path)
        if not path.is_file():
            raise InputError(f"{path}: no such appearance-encoder weights file.")
        try:
            payload = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as err:  # noqa: BLE001 - torch raises many kinds for bad files
            raise InputError(
                f"{path}: not a loadable weights file (torch.load with weights_only=True "
                f"failed: {type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''})."
            ) from None
        if not isinstance(payload, dict) or payload.get("format") != WEIGHTS_FORMAT:
            raise InputError(
                f"{path}: not an appearance-encoder weights file (field 'format' should be "
                f"{WEIGHTS_FORMAT!r}); make one with `perception train-encoder`."
            )
        if payload.get("version") != WEIGHTS_VERSION:
            raise InputError(
                f"{path}: field 'version' is {payload.get('version')!r}, this code reads "
                f"version {WEIGHTS_VERSION}."
            )
        config = payload.get("config")
        if not isinstance(config, dict) or any(k not in config for k in DEFAULT_CONFIG):
            raise InputError(f"{path}: field 'config' is missing keys of {sorted(DEFAULT_CONFIG)}.")
        stride = _stem_stride(config)
        try:
            net = EncoderNet(list(config["widths"]), int(config["dim"]), stride)
            net.load_state_dict(payload.get("state_dict"), strict=True)
        except Exception as err:  # noqa: BLE001
            raise InputError(
                f"{path}: field 'state_dict' does not fit the stored config ({err})."
            ) from None
        return cls(net, config, threads)
