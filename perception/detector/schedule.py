"""Learning-rate schedules, per optimiser step.

* ``plateau`` — the paper's: a constant rate that the trainer halves after epochs without
  a better validation figure (this module returns the rate it is given).
* ``cosine`` — the ``sim`` recipe's: a linear warm-up from ``warmup_start · lr`` over the
  first ``warmup_steps``, then a half cosine from ``lr`` down to ``final · lr`` at the last
  step of the last epoch (Loshchilov & Hutter 2017, without restarts).
"""

from __future__ import annotations

import math


def cosine_lr(step: int, total_steps: int, lr: float, warmup_steps: int = 300,
              warmup_start: float = 0.1, final: float = 0.05) -> float:
    """The rate at optimiser ``step`` (0-based) of ``total_steps``."""
    if warmup_steps > 0 and step < warmup_steps:
        return lr * (warmup_start + (1.0 - warmup_start) * step / warmup_steps)
    span = max(1, total_steps - warmup_steps)
    progress = min(1.0, (step - warmup_steps) / span)
    return lr * (final + (1.0 - final) * 0.5 * (1.0 + math.cos(math.pi * progress)))
