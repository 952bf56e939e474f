"""Track lifecycle state, the per-track bookkeeping, and the public per-frame output."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum
from typing import NamedTuple

import numpy as np


class TrackState(IntEnum):
    """Tentative until ``n_init`` hits, then confirmed; deleted tracks are dropped."""

    TENTATIVE = 1
    CONFIRMED = 2
    DELETED = 3


@dataclass(slots=True)
class TrackRecord:
    """Bookkeeping of one track; its Kalman mean and covariance are rows of the tracker's
    stacked arrays (same position in the tracker's list).

    Attributes:
        track_id: unique id, from 1.
        hits: measurement updates so far (1 at creation).
        age: frames since creation (1 at creation).
        time_since_update: frames since the last update.
        state: :class:`TrackState`.
        pending: normalised descriptors (D,) not yet in the gallery (all of a tentative
            track's; a confirmed track's from this frame).
        class_votes: class index → number of detections of that class.
        fresh: never predicted yet (its first noise terms are float32, as the reference).
        class_id: majority class of the detections so far (ties: the smallest index).
    """

    track_id: int
    hits: int = 1
    age: int = 1
    time_since_update: int = 0
    state: TrackState = TrackState.TENTATIVE
    pending: list[np.ndarray] = field(default_factory=list)
    class_votes: dict[int, int] = field(default_factory=dict)
    fresh: bool = True
    class_id: int = -1

    def vote(self, class_id: int) -> None:
        """Count one detection of ``class_id`` and update :attr:`class_id`, the majority
        class (ties: the smallest index)."""
        votes = self.class_votes
        n = votes[class_id] = votes.get(class_id, 0) + 1
        if class_id == self.class_id:  # (what the branches below would leave as is)
            return
        if self.class_id < 0:
            self.class_id = class_id
        elif class_id != self.class_id:
            best = self.class_votes[self.class_id]
            if n > best or (n == best and class_id < self.class_id):
                self.class_id = class_id


class TrackOutput(NamedTuple):
    """One track as output for one frame (an immutable named tuple).

    Attributes:
        track_id: unique id, from 1.
        box: ``(x1, y1, x2, y2)`` float px, from the Kalman state.
        class_id: majority class of the track's detections.
        centre: ``(u, v)`` box centre in px (the point the paper prints).
        age: frames since the track was created.
        time_since_update: 0 if updated this frame, 1 if missed only this frame.
        state: ``"confirmed"`` (only confirmed tracks are output).
        ground_xy: ``(x, y)`` in metres of the box's bottom centre on z = 0, or ``None``
            without calibration (or when that point lies above the horizon).
        tlwh: the same box as top-left x, y, width, height (px), computed as the
            reference's ``to_tlwh`` (what MOTChallenge files hold).
    """

    track_id: int
    box: tuple[float, float, float, float]
    class_id: int
    centre: tuple[float, float]
    age: int
    time_since_update: int
    state: str
    ground_xy: tuple[float, float] | None = None
    tlwh: tuple[float, float, float, float] | None = None
