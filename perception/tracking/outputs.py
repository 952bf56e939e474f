"""One frame's :class:`TrackOutput` list, built from the stacked Kalman states.

The box arithmetic is the reference's ``to_tlwh`` (``w = a h``, ``x = cx - w / 2``, ...)
done on Python floats: IEEE double operations, so every value is bit for bit what the
same numpy float64 arithmetic gives, without a dozen tiny array calls per frame.
"""

from __future__ import annotations

from collections.abc import Iterable
from itertools import repeat

import numpy as np

from perception.tracking.ground_projection import CameraModel, ground_positions
from perception.tracking.track import TrackOutput, TrackRecord, TrackState

_CONFIRMED = TrackState.CONFIRMED
_new_output = tuple.__new__  # a named tuple from all its fields, without its Python __new__


def state_to_tlwh(mean: np.ndarray) -> np.ndarray:
    """``(T, 8)`` Kalman states → ``(T, 4)`` top-left x, y, width, height (px)."""
    ret = mean[:, :4].copy()
    ret[:, 2] *= ret[:, 3]
    ret[:, :2] -= ret[:, 2:] / 2
    return ret


def frame_outputs(
    tracks: list[TrackRecord], mean: np.ndarray, camera: CameraModel | None
) -> list[TrackOutput]:
    """Confirmed tracks updated this frame or missed only this frame, in track order.

    Args:
        tracks: the tracker's live tracks; ``mean[i]`` is the state of ``tracks[i]``.
        mean: ``(T, 8)`` Kalman states.
        camera: calibration for ``ground_xy``, or ``None``.
    """
    rows = [i for i, t in enumerate(tracks) if t.state == _CONFIRMED and t.time_since_update <= 1]
    if not rows:
        return []
    picked = mean if len(rows) == len(mean) else mean.take(rows, axis=0)
    ground: Iterable[tuple[float, float] | None] = repeat(None)
    if camera is not None:
        tlwh = state_to_tlwh(picked)
        xyxy = np.concatenate([tlwh[:, :2], tlwh[:, :2] + tlwh[:, 2:]], axis=1)
        ground = [
            None if g[0] != g[0] else (g[0], g[1])  # NaN: above the horizon
            for g in ground_positions(camera, xyxy).tolist()
        ]
    out = []
    # (not strict: without a camera ``ground`` is an endless repeat of None)
    for i, (cx, cy, a, h), g in zip(rows, picked[:, :4].tolist(), ground, strict=False):
        t = tracks[i]
        w = a * h
        x = cx - w / 2
        y = cy - h / 2
        fields = (
            t.track_id,
            (x, y, x + w, y + h),
            t.class_id,
            (cx, cy),
            t.age,
            t.time_since_update,
            "confirmed",
            g,
            (x, y, w, h),
        )
        out.append(_new_output(TrackOutput, fields))  # TrackOutput(*fields), faster
    return out
