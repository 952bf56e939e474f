"""Tracker variants by name: ``build_tracker(kind, config)``.

``config`` is the ``tracker.*`` settings dict (``paddysim``'s ``--set tracker.KEY=…``);
each factory takes the keys it knows and ignores the others, and a key set to ``None``
means "this variant's default". Every tracker built here has ``update(boxes (N, 4) xyxy,
scores (N,), classes (N,), features (N, D) | None, camera=None) -> [TrackOutput]``,
``update_tlwh`` (the same with x, y, w, h boxes) and ``apply_ego_motion(H (3, 3))``.

| name | module | paper |
|---|---|---|
| ``deepsort`` | ``tracker`` | Wojke et al. 2017 (the reference, unchanged; the default) |
| ``sort`` | ``sort`` | Bewley et al. 2016 (no appearance) |
| ``bytetrack`` | ``bytetrack`` | Zhang et al. 2022 (second association, low scores) |
| ``strongsort`` | ``strongsort`` | Du et al. 2023 (EMA, NSA, fused cost, no cascade) |
| ``none`` | | no tracker (detection only): ``None`` |
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields

__all__ = ["BUILTIN_TRACKERS", "build_tracker", "uses_appearance"]


def _pick(cls, config: dict, rename: dict[str, str] | None = None) -> dict:
    """The dataclass ``cls``'s fields found in ``config`` (not None), under their names."""
    rename = rename or {}
    names = {f.name for f in fields(cls)}
    out = {}
    for key, value in config.items():
        name = rename.get(key, key)
        if name in names and value is not None:
            out[name] = value
    return out


def _deepsort(config: dict):
    from perception.tracking.config import TrackerConfig
    from perception.tracking.tracker import Tracker

    return Tracker(TrackerConfig(**_pick(TrackerConfig, config)))


def _strongsort(config: dict):
    from perception.tracking.strongsort import StrongSortConfig, StrongSortTracker

    return StrongSortTracker(StrongSortConfig(**_pick(StrongSortConfig, config)))


def _sort(config: dict):
    from perception.tracking.sort import SortConfig, SortTracker

    cfg = _pick(SortConfig, config)
    cfg.setdefault("new_track_confidence", cfg.get("min_confidence", 0.25))
    return SortTracker(SortConfig(**cfg))


def _bytetrack(config: dict):
    from perception.tracking.bytetrack import ByteTrackConfig, ByteTracker

    return ByteTracker(ByteTrackConfig(**_pick(ByteTrackConfig, config)))


BUILTIN_TRACKERS: dict[str, Callable[[dict], object]] = {
    "deepsort": _deepsort,
    "sort": _sort,
    "bytetrack": _bytetrack,
    "strongsort": _strongsort,
    "none": lambda config: None,
}

_APPEARANCE = {"deepsort", "strongsort"}


def uses_appearance(kind: str) -> bool:
    """Whether ``kind`` reads descriptors (the caller may skip the encoder otherwise)."""
    return kind in _APPEARANCE


def build_tracker(kind: str, config: dict) -> object | None:
    """The tracker ``kind`` configured from ``config`` (``None`` for ``"none"``).

    Raises:
        ValueError: an unknown ``kind`` (the message lists the known ones) or a bad value.
    """
    try:
        factory = BUILTIN_TRACKERS[kind]
    except KeyError:
        raise ValueError(f"tracker.kind: {kind!r} is not one of "
                         f"{', '.join(BUILTIN_TRACKERS)}") from None
    try:
        return factory(dict(config))
    except TypeError as err:
        raise ValueError(f"tracker settings: {err}") from None
