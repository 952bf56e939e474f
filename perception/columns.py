"""Parallel arrays as one table: the rows of a frozen dataclass whose array fields all have
``N`` rows (:class:`perception.mot_io.MotRows`, :class:`perception.tracking.detection
.Detections`)."""

from __future__ import annotations

from dataclasses import fields
from functools import cache
from typing import Self

import numpy as np


@cache
def _array_fields(cls: type) -> tuple[tuple[str, ...], str]:
    """The field names of ``cls`` in order, and the name of its first array field (typed
    ``np.ndarray``), which gives ``N``."""
    names = tuple(f.name for f in fields(cls))
    first = next(f.name for f in fields(cls) if "ndarray" in str(f.type))
    return names, first


class Columns:
    """Mixin for a frozen dataclass of ``(N, …)`` arrays (and plain attributes, kept as
    they are): ``len()`` is ``N``, :meth:`select` takes rows."""

    def __len__(self) -> int:
        return len(getattr(self, _array_fields(type(self))[1]))

    def select(self, index: np.ndarray) -> Self:
        """The rows at ``index``: an ``(N,)`` bool mask or an int array (in its order)."""
        names, _ = _array_fields(type(self))
        return type(self)(*(value[index] if isinstance(value, np.ndarray) else value
                            for value in (getattr(self, name) for name in names)))
