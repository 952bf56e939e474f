"""The one place a tracker kind becomes a tracker: :func:`build_tracker`.

``BUILTIN_TRACKERS`` maps a kind (``deepsort``) to a factory ``(config: dict) -> object``;
``none`` means no tracker; ``python:MODULE_OR_FILE.py:FACTORY`` loads a plug-in
(:mod:`perception.plugins`). Whatever the kind, the result is a :class:`TrackerAdapter`,
which drives the tracker through the plug-in signature

    ``update(boxes (N, 6) x1, y1, x2, y2, score, class; features (N, D) | None; image)``

and hands back a list of :class:`~perception.tracking.track.TrackOutput`. A built-in
tracker whose ``update`` also takes ``camera`` gets the frame's calibration.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable

import numpy as np

from perception.errors import InputError
from perception.plugins import build_plugin, is_plugin, plugin_name
from perception.tracking.track import TrackOutput


class PluginError(InputError):
    """A plug-in failed or broke its contract while running (its name is in the message)."""


class DeepSort:
    """deep SORT (:class:`perception.tracking.Tracker`) behind the plug-in signature."""

    def __init__(self, config: dict) -> None:
        from perception.tracking.config import TrackerConfig
        from perception.tracking.tracker import Tracker

        known = set(TrackerConfig.__dataclass_fields__) - {"camera"}
        params = {k: v for k, v in config.items() if k in known}
        try:
            self.tracker = Tracker(TrackerConfig(**params))
        except (TypeError, ValueError) as err:
            raise InputError(f"tracker settings: {err}") from None

    def update(self, boxes: np.ndarray, features: np.ndarray | None, image: np.ndarray | None,
               camera=None) -> list[TrackOutput]:
        """One frame; ``boxes`` ``(N, 6)``; ``image`` is not used."""
        return self.tracker.update(boxes[:, :4], boxes[:, 4], boxes[:, 5].astype(np.int64),
                                   features, camera=camera)


BUILTIN_TRACKERS: dict[str, Callable[[dict], object]] = {"deepsort": DeepSort}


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

    def update(self, boxes: np.ndarray, features: np.ndarray | None,
               image: np.ndarray | None = None, camera=None) -> list:
        """One frame: ``boxes`` ``(N, 6)`` x1, y1, x2, y2, score, class (px; class from 0);
        ``features`` ``(N, D)`` or None; ``image`` RGB ``(H, W, 3)`` uint8 (None in replay)."""
        extra = {"camera": camera} if self._camera else {}
        if not self.plugin:
            return self.tracker.update(boxes, features, image, **extra)  # type: ignore[attr-defined]
        try:
            out = self.tracker.update(boxes, features, image, **extra)  # type: ignore[attr-defined]
        except Exception as err:  # noqa: BLE001 - the plug-in's own failure, named
            raise PluginError(f"tracker plug-in {self.name}: update() raised "
                              f"{type(err).__name__}: {err}") from None
        return normalise_tracks(out, self.name)


def _output(track_id: object, box: object, class_id: object, name: str) -> TrackOutput:
    try:
        x1, y1, x2, y2 = (float(v) for v in np.asarray(box, dtype=np.float64).reshape(4))
        tid = int(track_id)  # type: ignore[call-overload]
    except (TypeError, ValueError):
        raise PluginError(f"tracker plug-in {name}: a track needs an integer id and a box of "
                          f"4 numbers x1, y1, x2, y2; got id {track_id!r}, box {box!r}") from None
    if not all(np.isfinite((x1, y1, x2, y2))):
        raise PluginError(f"tracker plug-in {name}: track {tid} has a non-finite box")
    cls = int(class_id) if class_id is not None else -1  # type: ignore[call-overload]
    return TrackOutput(tid, (x1, y1, x2, y2), cls, ((x1 + x2) / 2, (y1 + y2) / 2), 0, 0,
                       "confirmed", None, (x1, y1, x2 - x1, y2 - y1))


def normalise_tracks(out: object, name: str) -> list[TrackOutput]:
    """A plug-in's ``update`` result as TrackOutputs (see :class:`TrackerAdapter`)."""
    if out is None:
        return []
    if isinstance(out, np.ndarray):
        if out.ndim != 2 or out.shape[1] not in (5, 6):
            raise PluginError(f"tracker plug-in {name}: update() returned an array of shape "
                              f"{out.shape}; expected (M, 5) or (M, 6) id, x1, y1, x2, y2"
                              "[, class]")
        return [_output(r[0], r[1:5], r[5] if len(r) > 5 else None, name) for r in out.tolist()]
    if not hasattr(out, "__iter__"):
        raise PluginError(f"tracker plug-in {name}: update() returned {type(out).__name__}; "
                          "expected a list of tracks or an (M, 5) array")
    tracks = []
    for t in out:  # type: ignore[attr-defined]
        if isinstance(t, TrackOutput):
            tracks.append(t)
        elif isinstance(t, dict):
            tracks.append(_output(t.get("track_id", t.get("id")), t.get("box"),
                                  t.get("class_id"), name))
        elif hasattr(t, "box"):
            tracks.append(_output(getattr(t, "track_id", getattr(t, "id", None)), t.box,
                                  getattr(t, "class_id", None), name))
        else:
            raise PluginError(f"tracker plug-in {name}: update() returned {type(t).__name__} "
                              "items; expected objects or dicts with track_id and box, or an "
                              "(M, 5) array")
    return tracks
