"""An RTK-GPS receiver model: position with Gaussian noise at a fixed rate, heading from
a dual-antenna/INS solution with its own noise, and optional dropouts (no fix)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class GpsFix:
    """One solution: time (s), position (2,) m in the field frame, heading (rad)."""

    t: float
    xy: np.ndarray
    heading: float


@dataclass
class RtkGps:
    """Samples the true pose at ``rate`` Hz with ``sigma`` m position noise (per axis),
    ``heading_sigma`` rad heading noise, and drops a fix with probability ``dropout``."""

    rng: np.random.Generator
    sigma: float = 0.02
    rate: float = 10.0
    heading_sigma: float = 0.005
    dropout: float = 0.0
    _next_t: float = 0.0
    last: GpsFix | None = None

    def due(self, t: float) -> bool:
        """Whether a fix is due at time ``t`` (s): ``update`` draws noise only then."""
        return t + 1e-9 >= self._next_t

    def update(self, t: float, true_xy: np.ndarray, true_heading: float) -> GpsFix | None:
        """A new fix when one is due at time ``t`` (s), else None."""
        if t + 1e-9 < self._next_t:
            return None
        self._next_t += 1.0 / self.rate
        noise = self.rng.normal(0.0, 1.0, 3)  # always draw: dropouts keep the stream aligned
        drop = self.rng.random() < self.dropout
        if drop:
            return None
        self.last = GpsFix(t, np.asarray(true_xy, float) + self.sigma * noise[:2],
                           float(true_heading + self.heading_sigma * noise[2]))
        return self.last
