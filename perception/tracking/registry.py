"""The one place a tracker kind becomes a tracker: :func:`build_tracker`.

``BUILTIN_TRACKERS`` maps a kind to a factory ``(config: dict) -> object``; ``none`` means
no tracker; ``python:MODULE_OR_FILE.py:FACTORY`` loads a plug-in (:mod:`perception.plugins`).
Whatever the kind, the result is a :class:`TrackerAdapter`, which drives the tracker
through the plug-in signature

    ``update(boxes (N, 6) x1, y1, x2, y2, score, class; features (N, D) | None; image)``

and hands back a list of :class:`~perception.tracking.track.TrackOutput`. A tracker whose
``update`` also takes ``camera`` gets the frame's calibration, and one with
``apply_ego_motion(H (3, 3))`` gets the camera's image motion between frames.

``config`` is the ``tracker.*`` settings dict (``paddysim``'s ``--set tracker.KEY=…``); each
built-in factory takes the keys it knows and ignores the others, and a key set to ``None``
means "this variant's default". :func:`detection_gates` lists the score and height
thresholds a built-in applies to each detection, with those defaults resolved, and
:func:`threshold_warnings` checks a run's detections against them (a stack whose scores sit
below the tracker's thresholds gets no track, and is told so).

| name | module | paper |
|---|---|---|
| ``deepsort`` | ``tracker`` | Wojke et al. 2017 (the reference, unchanged; the default) |
| ``sort`` | ``sort`` | Bewley et al. 2016 (no appearance) |
| ``bytetrack`` | ``bytetrack`` | Zhang et al. 2022 (second association, low scores) |
| ``strongsort`` | ``strongsort`` | Du et al. 2023 (EMA, NSA, fused cost, no cascade) |
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np

from perception.errors import InputError, PluginError
from perception.plugin_adapters import normalise_tracks
from perception.plugins import build_plugin, is_plugin, plugin_name
from perception.tracking.track import TrackOutput

__all__ = ["BUILTIN_TRACKERS", "DetectionGate", "PluginError", "TrackerAdapter", "build_tracker",
           "build_variant", "detection_gates", "threshold_warnings", "tracker_kinds",
           "uses_appearance"]


def _pick(cls, config: dict, drop: frozenset[str] = frozenset({"camera"})) -> dict:
    """The dataclass ``cls``'s fields found in ``config`` (not None)."""
    names = {f.name for f in fields(cls)} - drop
    return {k: v for k, v in config.items() if k in names and v is not None}


class BuiltinTracker:
    """A built-in variant (``update(boxes (N, 4) xyxy, scores, classes, features,
    camera=None)``) behind the plug-in signature."""

    def __init__(self, tracker: object) -> None:
        self.tracker = tracker

    def update(self, boxes: np.ndarray, features: np.ndarray | None, image: np.ndarray | None,
               camera=None) -> list[TrackOutput]:
        """One frame; ``boxes`` ``(N, 6)``; ``image`` is not used."""
        return self.tracker.update(boxes[:, :4], boxes[:, 4], boxes[:, 5].astype(np.int64),  # type: ignore[attr-defined]
                                   features, camera=camera)

    def apply_ego_motion(self, transform: np.ndarray) -> None:
        """Warp the tracks' predicted states by the camera's image motion ``(3, 3)``."""
        self.tracker.apply_ego_motion(transform)  # type: ignore[attr-defined]


def _built(make: Callable[[], object]) -> BuiltinTracker:
    try:
        return BuiltinTracker(make())
    except (TypeError, ValueError) as err:
        raise InputError(f"tracker settings: {err}") from None


def _deepsort(config: dict) -> BuiltinTracker:
    from perception.tracking.config import TrackerConfig
    from perception.tracking.tracker import Tracker

    return _built(lambda: Tracker(TrackerConfig(**_pick(TrackerConfig, config))))


def _strongsort(config: dict) -> BuiltinTracker:
    from perception.tracking.variants.strongsort import StrongSortConfig, StrongSortTracker

    return _built(lambda: StrongSortTracker(StrongSortConfig(**_pick(StrongSortConfig, config))))


def _sort_settings(config: dict) -> dict:
    from perception.tracking.variants.sort import SortConfig

    cfg = _pick(SortConfig, config)
    cfg.setdefault("new_track_confidence", cfg.get("min_confidence", 0.25))
    return cfg


def _sort(config: dict) -> BuiltinTracker:
    from perception.tracking.variants.sort import SortConfig, SortTracker

    cfg = _sort_settings(config)
    return _built(lambda: SortTracker(SortConfig(**cfg)))


def _bytetrack(config: dict) -> BuiltinTracker:
    from perception.tracking.variants.bytetrack import ByteTrackConfig, ByteTracker

    return _built(lambda: ByteTracker(ByteTrackConfig(**_pick(ByteTrackConfig, config))))


BUILTIN_TRACKERS: dict[str, Callable[[dict], object]] = {
    "deepsort": _deepsort,
    "sort": _sort,
    "bytetrack": _bytetrack,
    "strongsort": _strongsort,
}

_APPEARANCE = {"deepsort", "strongsort"}


def uses_appearance(kind: str) -> bool:
    """Whether ``kind`` reads descriptors (the caller may skip the encoder otherwise);
    a plug-in is assumed to."""
    return kind in _APPEARANCE or is_plugin(kind)


def build_variant(kind: str, config: dict) -> object:
    """The built-in variant's own object (its ``update(boxes xyxy, scores, classes,
    features)``, ``update_tlwh`` and ``config``), for tools that drive it directly
    (``perception track``, the bench)."""
    factory = BUILTIN_TRACKERS.get(kind)
    if factory is None:
        raise InputError(f"tracker.kind: {kind!r} is not one of {', '.join(BUILTIN_TRACKERS)}")
    return factory({k: v for k, v in config.items() if k != "kind"}).tracker  # type: ignore[attr-defined]


def tracker_kinds() -> list[str]:
    """The kinds :func:`build_tracker` knows, for messages and ``--help``."""
    return [*BUILTIN_TRACKERS, "none", "python:MODULE_OR_FILE.py:FACTORY"]


def build_tracker(kind: str, config: dict) -> TrackerAdapter | None:
    """The tracker of ``kind`` made from the ``tracker.*`` settings ``config``; ``None`` for
    ``none``. An unknown kind or a plug-in that does not load is an InputError."""
    settings = {k: v for k, v in config.items() if k != "kind"}
    if kind == "none":
        return None
    if is_plugin(kind):
        obj = build_plugin(kind, settings, "tracker.kind", "update")
        return TrackerAdapter(obj, plugin_name(kind), plugin=True)
    factory = BUILTIN_TRACKERS.get(kind)
    if factory is None:
        raise InputError(f"tracker.kind: {kind!r} is not one of {', '.join(tracker_kinds())}")
    return TrackerAdapter(factory(settings), kind, plugin=False)


class TrackerAdapter:
    """Any tracker behind one call: ``update(boxes (N, 6), features | None, image, camera)``.

    A plug-in's result is checked and normalised: a sequence of objects (or mappings) with
    ``track_id`` (or ``id``) and ``box`` (xyxy px), or an ``(M, 5)`` / ``(M, 6)`` array
    ``id, x1, y1, x2, y2[, class]``. Its exceptions become a :class:`PluginError` naming it.
    """

    def __init__(self, tracker: object, name: str, plugin: bool) -> None:
        self.tracker, self.name, self.plugin = tracker, name, plugin
        try:
            params = inspect.signature(tracker.update).parameters  # type: ignore[attr-defined]
        except (TypeError, ValueError):
            params = {}
        self._camera = "camera" in params
        self.frame = 0  # frames updated so far (a plug-in's errors name the frame, from 1)

    def update(self, boxes: np.ndarray, features: np.ndarray | None,
               image: np.ndarray | None = None, camera=None) -> list:
        """One frame: ``boxes`` ``(N, 6)`` x1, y1, x2, y2, score, class (px; class from 0);
        ``features`` ``(N, D)`` or None; ``image`` RGB ``(H, W, 3)`` uint8 (None in replay)."""
        extra = {"camera": camera} if self._camera else {}
        self.frame += 1
        if not self.plugin:
            return self.tracker.update(boxes, features, image, **extra)  # type: ignore[attr-defined]
        try:
            out = self.tracker.update(boxes, features, image, **extra)  # type: ignore[attr-defined]
        except Exception as err:  # noqa: BLE001 - the plug-in's own failure, named
            raise PluginError(f"tracker plug-in {self.name}: update() raised "
                              f"{type(err).__name__}: {err} (on frame {self.frame})") from None
        return normalise_tracks(out, self.name, self.frame)

    @property
    def supports_ego_motion(self) -> bool:
        """Whether the tracker can take the camera's image motion."""
        return hasattr(self.tracker, "apply_ego_motion")

    def apply_ego_motion(self, transform: np.ndarray) -> None:
        """Hand the camera's image motion ``(3, 3)`` since the last frame to the tracker
        (before :meth:`update`); a tracker without ``apply_ego_motion`` ignores it."""
        if self.supports_ego_motion:
            self.tracker.apply_ego_motion(transform)  # type: ignore[attr-defined]


@dataclass(frozen=True)
class DetectionGate:
    """A tracker setting that a detection must reach to count.

    Attributes:
        key: the ``tracker.*`` setting (``min_confidence``).
        value: its value in the tracker as built (a null setting: the variant's default).
        measure: what it is compared with: ``score`` (0–1) or ``height`` (px).
        role: what a detection below it misses, for messages.
    """

    key: str
    value: float
    measure: str
    role: str


_DROPPED = "to be kept"
_START = "to start a track"
_GATES: dict[str, tuple[tuple[str, str, str], ...]] = {
    "deepsort": (("min_confidence", "score", _DROPPED), ("min_detection_height", "height",
                                                         _DROPPED)),
    "strongsort": (("min_confidence", "score", _DROPPED), ("min_detection_height", "height",
                                                           _DROPPED)),
    "sort": (("min_confidence", "score", _DROPPED), ("new_track_confidence", "score", _START)),
    "bytetrack": (("min_confidence", "score", _DROPPED),
                  ("high_confidence", "score", "for the first association, the one that "
                   "starts tracks"),
                  ("new_track_confidence", "score", _START)),
}


def _variant_config(kind: str, config: dict) -> object:
    """The built-in ``kind``'s config dataclass as :func:`build_tracker` makes it."""
    from perception.tracking.config import TrackerConfig
    from perception.tracking.variants.bytetrack import ByteTrackConfig
    from perception.tracking.variants.sort import SortConfig
    from perception.tracking.variants.strongsort import StrongSortConfig

    if kind == "sort":
        return SortConfig(**_sort_settings(config))
    cls = {"deepsort": TrackerConfig, "strongsort": StrongSortConfig,
           "bytetrack": ByteTrackConfig}[kind]
    return cls(**_pick(cls, config))


def detection_gates(kind: str, config: dict) -> list[DetectionGate]:
    """The thresholds the built-in tracker ``kind`` applies to each detection, with the
    values its ``tracker.*`` settings ``config`` give it (nulls resolved to the variant's
    defaults); ``[]`` for ``none``, a plug-in, or settings it refuses."""
    if kind not in _GATES:
        return []
    try:
        cfg = _variant_config(kind, {k: v for k, v in config.items() if k != "kind"})
    except (InputError, TypeError, ValueError):
        return []
    return [DetectionGate(key, float(getattr(cfg, key)), measure, role)
            for key, measure, role in _GATES[kind]]


def _spread(values: np.ndarray, what: str, unit: str, digits: int) -> str:
    lo, med, hi = (float(v) for v in np.quantile(values, (0.0, 0.5, 1.0)))
    return (f"{len(values)} detection {what} (median {med:.{digits}f}{unit}, range "
            f"{lo:.{digits}f}–{hi:.{digits}f}{unit})")


def threshold_warnings(config: dict, scores: np.ndarray, heights: np.ndarray,
                       frames: np.ndarray, n_tracks: int, share: float = 0.95,
                       min_frames: int = 10) -> list[str]:
    """Warnings (one line each) when a run's tracker could hardly use its detections.

    Args:
        config: the ``tracker.*`` settings, ``kind`` included.
        scores: ``(N,)`` the run's detection scores (0–1).
        heights: ``(N,)`` their box heights (px).
        frames: ``(N,)`` the frame of each detection.
        n_tracks: the track boxes the tracker output over the run.
        share: a threshold above this share of the detections warns.
        min_frames: with no gate at fault, zero tracks over at least this many frames with
            detections warns.

    A gate (:func:`detection_gates`) whose value is above ``share`` of the scores (or
    heights) — strictly: a detection at the threshold passes — gives one line naming every
    such setting, the share, the distribution and a value to try; else a tracker that
    output no track although ``min_frames`` frames had detections gives one line.
    """
    kind = str(config.get("kind", "none"))
    scores = np.asarray(scores, np.float64).reshape(-1)
    if kind == "none" or not len(scores):
        return []
    heights = np.asarray(heights, np.float64).reshape(-1)
    name = plugin_name(kind) if is_plugin(kind) else kind
    by_measure: dict[str, list[tuple[DetectionGate, float]]] = {}
    for gate in detection_gates(kind, config):
        values = scores if gate.measure == "score" else heights
        below = float(np.mean(values < gate.value))
        if gate.value > 0 and below >= share:
            by_measure.setdefault(gate.measure, []).append((gate, below))
    out = []
    for measure, found in by_measure.items():
        values = scores if measure == "score" else heights
        unit, digits = ("", 2) if measure == "score" else (" px", 0)
        parts = [f"tracker.{g.key} {g.value:g}{unit} ({g.role}) is above "
                 + ("all" if below == 1 else f"{math.floor(100 * below)} %")
                 for g, below in found]
        low = float(np.quantile(values, 0.05))
        hint = math.floor(low * 20) / 20 if measure == "score" else float(math.floor(low))
        sets = " ".join(f"--set tracker.{g.key}={hint:g}" for g, _ in found)
        out.append(f"tracker {name} drops almost every detection: " + " and ".join(parts)
                   + f" of the {_spread(values, measure + 's', unit, digits)}; it output "
                   f"{n_tracks} track boxes. Lower {'them' if len(found) > 1 else 'it'}, "
                   f"e.g. {sets}")
    if not out and n_tracks == 0:
        with_dets = len(np.unique(np.asarray(frames).reshape(-1)))
        if with_dets >= min_frames:
            out.append(f"tracker {name} output no track although {with_dets} frames had "
                       f"detections, {_spread(scores, 'scores', '', 2)}: check its "
                       "tracker.* settings against the detector's scores and boxes")
    return out
