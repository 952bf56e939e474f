"""An exponential moving average of a model's weights (Polyak averaging), as YOLOv5 keeps.

After each optimiser step, every floating tensor of the average moves towards the live
model's: ``avg ← d·avg + (1 − d)·live`` with ``d = decay · (1 − exp(−updates / ramp))``,
so that the first few hundred steps, when the live weights move fast, are not averaged
in for long. BatchNorm's running statistics are buffers and are averaged the same way.
The average is what the ``sim`` recipe validates and ships: it is smoother than any one
step's weights.
"""

from __future__ import annotations

import copy
import math

import torch
from torch import nn


class ModelEMA:
    """The running average of ``model``.

    Attributes:
        module: the averaged copy (eval mode, no gradients).
        updates: optimiser steps seen. decay: the asymptotic ``d``. ramp: steps to warm up.
    """

    def __init__(self, model: nn.Module, decay: float = 0.9995, ramp: float = 1000.0,
                 updates: int = 0) -> None:
        self.module = copy.deepcopy(model).eval()
        for p in self.module.parameters():
            p.requires_grad_(False)
        self.decay, self.ramp, self.updates = float(decay), float(ramp), int(updates)

    def factor(self) -> float:
        """The current ``d``."""
        return self.decay * (1.0 - math.exp(-self.updates / self.ramp))

    @torch.no_grad()
    def update(self, model: nn.Module) -> None:
        """Fold in the live ``model``'s tensors after one optimiser step."""
        self.updates += 1
        d = self.factor()
        live = model.state_dict()
        for name, avg in self.module.state_dict().items():
            if avg.dtype.is_floating_point:
                avg.mul_(d).add_(live[name].detach(), alpha=1.0 - d)
            else:
                avg.copy_(live[name])

    def state_dict(self) -> dict:
        return {"state_dict": self.module.state_dict(), "updates": self.updates,
                "decay": self.decay, "ramp": self.ramp}

    def load_state_dict(self, state: dict) -> None:
        self.module.load_state_dict(state["state_dict"])
        self.updates = int(state["updates"])
