"""Torch dataset for training: letterboxed images, random flips, targets in input pixels.

Each item is ``(image (3, S, S) float32 in [0, 1], boxes (N, 5) class, x1, y1, x2, y2)``;
:func:`collate` stacks a batch into ``(B, 3, S, S)`` and ``(M, 6)`` targets
``batch_index, class, x1, y1, x2, y2`` (the layout loss.py expects).
"""

from __future__ import annotations

import numpy as np
import torch
from torch.utils.data import Dataset

from perception.detector.datasets import Sample, load_sample
from perception.detector.letterbox import letterbox, letterbox_boxes


class DetectionDataset(Dataset):
    """Samples letterboxed to ``size``; with ``augment``, flips as in the paper.

    Horizontal and vertical flips are each applied with probability 0.5, drawn from a
    generator seeded by ``seed`` and the item index and epoch (reproducible per epoch).
    """

    def __init__(self, samples: list[Sample], names: tuple[str, ...], size: int,
                 augment: bool = False, seed: int = 0) -> None:
        self.samples = samples
        self.names = names
        self.size = size
        self.augment = augment
        self.seed = seed
        self.epoch = 0

    def __len__(self) -> int:
        return len(self.samples)

    def __getitem__(self, index: int) -> tuple[torch.Tensor, torch.Tensor]:
        image, boxes = load_sample(self.samples[index], self.names)
        boxed, info = letterbox(image, self.size)
        xyxy = letterbox_boxes(boxes[:, 1:], info)
        if self.augment:
            rng = np.random.default_rng((self.seed, self.epoch, index))
            if rng.random() < 0.5:
                boxed = boxed[:, ::-1]
                xyxy[:, [0, 2]] = self.size - xyxy[:, [2, 0]]
            if rng.random() < 0.5:
                boxed = boxed[::-1]
                xyxy[:, [1, 3]] = self.size - xyxy[:, [3, 1]]
        tensor = torch.from_numpy(np.ascontiguousarray(boxed.transpose(2, 0, 1))).float() / 255.0
        out = np.concatenate([boxes[:, :1], xyxy], axis=1).astype(np.float32)
        return tensor, torch.from_numpy(out)


def collate(batch: list[tuple[torch.Tensor, torch.Tensor]]) -> tuple[torch.Tensor, torch.Tensor]:
    """Stack images; concatenate boxes with their batch index in front → ``(M, 6)``."""
    images = torch.stack([b[0] for b in batch])
    targets = [torch.cat([torch.full((len(b[1]), 1), float(i)), b[1]], dim=1) for i, b in enumerate(batch)]
    return images, torch.cat(targets) if targets else torch.zeros(0, 6)
