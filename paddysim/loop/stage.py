"""What the closed loop asks of perception: :class:`FrameResult` and the
:class:`PerceptionStage` protocol (a leaf module: it imports nothing of the project).

A stage takes frames in order and hands back finished ones, possibly later:
``submit(frame, gts)`` returns the ``(frame, gts, result)`` triples done so far, in frame
order; ``flush()`` the rest; ``timing_ms()`` the median ms per stage; ``close()`` frees it.
``info`` names the parts: ``{"detector", "encoder", "tracker"}`` ("none" where absent).
Inline (:class:`InlineStage`), overlapped (:mod:`paddysim.loop.overlap`), plug-in and replay
(:mod:`paddysim.loop.replay`) perception all implement it; the runner knows nothing else.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np


@dataclass
class FrameResult:
    """What perception returns for a frame.

    Attributes:
        detections: ``(N, 6)`` x1, y1, x2, y2 (px), score, class (model index, from 0).
        tracks: objects with ``track_id``, ``box`` (xyxy px), ``centre``, ``class_id``.
        features: ``(N, D)`` float32 appearance descriptors given to the tracker, or None.
    """

    detections: np.ndarray = field(default_factory=lambda: np.zeros((0, 6), np.float32))
    tracks: list = field(default_factory=list)
    features: np.ndarray | None = None


Triple = tuple[Any, list, FrameResult]


@runtime_checkable
class PerceptionStage(Protocol):
    """Perception as the runner drives it (see the module doc)."""

    info: dict[str, str]

    def submit(self, frame: Any, gts: list) -> list[Triple]: ...

    def flush(self) -> list[Triple]: ...

    def timing_ms(self) -> dict[str, float]: ...

    def close(self) -> None: ...


class InlineStage:
    """A callable ``(frame, gts) -> FrameResult`` run in this process: every submitted
    frame comes straight back. ``info`` is taken from the callable's ``info``."""

    overlapped = False

    def __init__(self, perceive: Callable[[Any, list], FrameResult]) -> None:
        self.perceive = perceive
        self.info = dict(getattr(perceive, "info", {"detector": "custom", "encoder": "none",
                                                    "tracker": "none"}))

    def submit(self, frame: Any, gts: list) -> list[Triple]:
        return [(frame, gts, self.perceive(frame, gts))]

    def flush(self) -> list[Triple]:
        return []

    def timing_ms(self) -> dict[str, float]:
        timing = getattr(self.perceive, "timing_ms", None)
        return timing() if timing is not None else {}

    def close(self) -> None:
        close = getattr(self.perceive, "close", None)
        if close is not None:
            close()


def as_stage(perception: object) -> PerceptionStage | None:
    """None, a stage, or a callable ``(frame, gts) -> FrameResult`` → a stage or None."""
    if perception is None:
        return None
    if isinstance(perception, PerceptionStage):
        return perception
    if callable(perception):
        return InlineStage(perception)  # type: ignore[arg-type]
    raise TypeError(f"not a perception stage: {type(perception).__name__}")
