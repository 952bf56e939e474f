"""Seeded random streams: every random choice in a run draws from the scenario's seed.

Each consumer gets its own stream, keyed by a name, so that adding a draw in one place
does not shift the numbers drawn in another: ``stream(seed, "gps")``.
"""

from __future__ import annotations

import zlib

import numpy as np


def stream(seed: int, name: str) -> np.random.Generator:
    """An independent generator for ``name`` under ``seed``."""
    return np.random.default_rng([int(seed), zlib.crc32(name.encode("utf-8"))])
