"""Torch dataset for training: letterboxed images, augmentations (augment.py), targets in
input pixels.

Each item is ``(image (3, H, W) float32 in [0, 1], boxes (N, 5) class, x1, y1, x2, y2)``;
:func:`collate` stacks a batch into ``(B, 3, H, W)`` and ``(M, 6)`` targets
``batch_index, class, x1, y1, x2, y2`` (the layout loss.py expects).
"""

from __future__ import annotations

import numpy as np
import torch
from torch.utils.data import Dataset

from perception.detector.augment import (
    AugmentConfig,
    hflip,
    hsv_jitter,
    mosaic,
    random_affine,
    vflip,
)
from perception.detector.datasets import Sample, load_sample
from perception.detector.letterbox import letterbox, letterbox_boxes


class DetectionDataset(Dataset):
    """Samples letterboxed to ``size`` (a square's side or ``(W, H)``), augmented as ``aug`` says (none when ``augment`` is
    false; the paper's flips by default).

    Every draw comes from a generator seeded by ``seed``, the epoch and the item index
    (reproducible per epoch, the same whatever the worker count).
    """

    def __init__(self, samples: list[Sample], names: tuple[str, ...], size: int | tuple[int, int],
                 augment: bool = False, seed: int = 0, aug: AugmentConfig | None = None) -> None:
        self.samples = samples
        self.names = names
        self.size = size
        self.augment = augment
        self.aug = aug or AugmentConfig.paper()
        self.seed = seed
        self.epoch = 0

    def __len__(self) -> int:
        return len(self.samples)

    def _letterboxed(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        image, boxes = load_sample(self.samples[index], self.names)
        boxed, info = letterbox(image, self.size)
        xyxy = letterbox_boxes(boxes[:, 1:], info)
        return boxed, np.concatenate([boxes[:, :1], xyxy], axis=1).astype(np.float32)

    def __getitem__(self, index: int) -> tuple[torch.Tensor, torch.Tensor]:
        if not self.augment:
            boxed, boxes = self._letterboxed(index)
        else:
            a = self.aug
            rng = np.random.default_rng((self.seed, self.epoch, index))
            if a.mosaic and rng.random() < a.mosaic:
                picks = [index, *rng.integers(0, len(self.samples), 3).tolist()]
                loaded = [load_sample(self.samples[i], self.names) for i in picks]
                boxed, boxes = mosaic([im for im, _ in loaded], [b for _, b in loaded],
                                      self.size, rng, a.min_kept)
            else:
                boxed, boxes = self._letterboxed(index)
                if a.scale or a.translate:
                    boxed, boxes = random_affine(boxed, boxes, rng, a.scale, a.translate,
                                                 a.min_kept)
            if rng.random() < a.hflip:
                boxed, boxes = hflip(boxed, boxes)
            if rng.random() < a.vflip:
                boxed, boxes = vflip(boxed, boxes)
            if any(a.hsv):
                boxed = hsv_jitter(boxed, rng, a.hsv)
        tensor = torch.from_numpy(np.ascontiguousarray(boxed.transpose(2, 0, 1))).float() / 255.0
        return tensor, torch.from_numpy(np.ascontiguousarray(boxes, dtype=np.float32))


def collate(batch: list[tuple[torch.Tensor, torch.Tensor]]) -> tuple[torch.Tensor, torch.Tensor]:
    """Stack images; concatenate boxes with their batch index in front → ``(M, 6)``."""
    images = torch.stack([b[0] for b in batch])
    targets = [torch.cat([torch.full((len(b[1]), 1), float(i)), b[1]], dim=1) for i, b in enumerate(batch)]
    return images, torch.cat(targets) if targets else torch.zeros(0, 6)
