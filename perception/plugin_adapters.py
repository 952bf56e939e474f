"""Detector and encoder plug-ins behind the stack's calls, their results checked, and the
check of a tracker plug-in's result (:func:`normalise_tracks`).

Every result is checked in full, every frame: its type and shape, and each value (finite;
boxes ordered, x1 <= x2 and y1 <= y2; scores in [0, 1]; class ids among the detector's
classes). A plug-in that raises, or returns anything else, stops the run with a
:class:`~perception.tracking.registry.PluginError` that names it, the frame (counted from 1,
as in MOTChallenge files) and the column at fault (and, from a worker process, comes back to
the parent with that message).
"""

from __future__ import annotations

import numpy as np

from perception import CLASS_NAMES  # the detector's classes, by model index from 0
from perception.errors import PluginError
from perception.tracking.track import TrackOutput

DET_COLUMNS = ("x1", "y1", "x2", "y2", "score", "class_id")
_CLASSES_TEXT = ", ".join(f"{i} {n}" for i, n in enumerate(CLASS_NAMES))
_DET_LAYOUT = "(N, 6) x1, y1, x2, y2 (px), score in [0, 1], class_id (" + _CLASSES_TEXT + ")"
MAX_TRACK_ID = 2 ** 53  # a plug-in's ids are read as floats (_whole): exact below this


def _numeric_array(out: object) -> np.ndarray | None:
    """``out`` as a float64 array, or None when it is not an array of numbers."""
    if out is None or isinstance(out, (str, bytes)):
        return None
    try:
        arr = np.asarray(out)
    except (TypeError, ValueError):  # ragged nesting
        return None
    if arr.dtype.kind not in "iuf" and not (arr.size == 0 and arr.dtype.kind in "O"):
        return None
    try:
        return arr.astype(np.float64)
    except (TypeError, ValueError):
        return None


def check_detections(out: object, name: str, frame: int) -> np.ndarray:
    """A detector plug-in's ``detect`` result as ``(N, 6)`` float32, checked in full (see
    the module doc); ``frame`` (from 1) is named in the error."""
    where, on = f"detector plug-in {name}: detect() returned", f"on frame {frame}"
    dets = _numeric_array(out)
    if dets is None:
        shown = "None" if out is None else type(out).__name__
        kind = getattr(getattr(out, "dtype", None), "name", None)
        raise PluginError(f"{where} {shown}{f' of {kind}' if kind else ''} {on}, not an "
                          f"array of numbers; expected {_DET_LAYOUT}.")
    if dets.size == 0 and dets.shape in ((0,), (0, 6)):
        return np.zeros((0, 6), np.float32)
    if dets.ndim != 2 or dets.shape[1] != 6:
        raise PluginError(f"{where} shape {dets.shape} {on}; expected {_DET_LAYOUT} "
                          "(one row per detection, also for a single one).")
    with np.errstate(over="ignore"):  # out of float32's range: inf, refused below
        as32 = dets.astype(np.float32)

    def fail(bad: np.ndarray, col: int, want: str) -> None:
        if bad.any():
            row = int(np.argmax(bad))
            shown = dets[row, col]
            want = want.format(*(float(v) for v in dets[row]))
            raise PluginError(f"{where} {DET_COLUMNS[col]} = {float(shown)!r:.12} in row "
                              f"{row + 1} (column {col + 1}, {DET_COLUMNS[col]}) {on}; expected "
                              f"{want}. The layout is {_DET_LAYOUT}.")

    for col in range(6):
        fail(~np.isfinite(dets[:, col]), col, "a finite number")
        fail(~np.isfinite(as32[:, col]), col, "a number within float32's range")
    fail(dets[:, 2] < dets[:, 0], 2, "x2 >= x1 = {0!r} (the right edge not left of the left)")
    fail(dets[:, 3] < dets[:, 1], 3, "y2 >= y1 = {1!r} (the bottom edge not above the top)")
    fail((dets[:, 4] < 0) | (dets[:, 4] > 1), 4, "a score in [0, 1]")
    cls = dets[:, 5]
    fail((cls != np.round(cls)) | (cls < 0) | (cls >= len(CLASS_NAMES)), 5,
         f"a class id of the detector's classes ({_CLASSES_TEXT})")
    return as32


class DetectorAdapter:
    """``detect(image (H, W, 3) uint8 RGB) -> (N, 6) float32`` of a detector plug-in; each
    call is one frame (counted from 1 for the messages)."""

    def __init__(self, detector: object, name: str) -> None:
        self.detector, self.name = detector, name
        self.frame = 0

    def detect(self, image: np.ndarray) -> np.ndarray:
        """The plug-in's boxes x1, y1, x2, y2, score, class_id (px; class 0 or 1), checked."""
        self.frame += 1
        try:
            out = self.detector.detect(image)  # type: ignore[attr-defined]
        except Exception as err:  # noqa: BLE001 - the plug-in's own failure, named
            raise PluginError(f"detector plug-in {self.name}: detect() raised "
                              f"{type(err).__name__}: {err} (on frame {self.frame})") from None
        return check_detections(out, self.name, self.frame)


class EncoderAdapter:
    """``(image, boxes (N, 4) xyxy px) -> (N, D) float32`` of an encoder plug-in
    (its method ``encode(image, boxes)``); each call is one frame."""

    def __init__(self, encoder: object, name: str) -> None:
        self.encoder, self.name = encoder, name
        self.frame = 0

    def __call__(self, image: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        self.frame += 1
        where, on = f"encoder plug-in {self.name}: encode()", f"on frame {self.frame}"
        try:
            out = self.encoder.encode(image, boxes)  # type: ignore[attr-defined]
        except Exception as err:  # noqa: BLE001 - the plug-in's own failure, named
            raise PluginError(f"{where} raised {type(err).__name__}: {err} ({on})") from None
        feats = _numeric_array(out)
        if feats is None:
            raise PluginError(f"{where} returned {type(out).__name__} {on}, not an array of "
                              f"numbers; expected (N, D) descriptors, one row per box.")
        if feats.ndim != 2 or len(feats) != len(boxes) or feats.shape[1] < 1:
            raise PluginError(f"{where} returned shape {feats.shape} for {len(boxes)} boxes "
                              f"{on}; expected (N, D)")
        feats32 = feats.astype(np.float32)
        if not np.isfinite(feats32).all():
            row, col = (int(v) for v in np.argwhere(~np.isfinite(feats32))[0])
            raise PluginError(f"{where} returned a non-finite value {feats[row, col]!r} in "
                              f"row {row + 1}, column {col + 1} {on}; expected finite numbers")
        return feats32


def _whole(value: object) -> int | None:
    """``value`` as an int when it is an integral number (not a bool, not a string)."""
    if isinstance(value, (bool, np.bool_, str, bytes)) or value is None:
        return None
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    if not np.isfinite(number) or number != round(number):
        return None
    return int(number)


def _output(track_id: object, box: object, class_id: object, name: str, frame: int,
            index: int) -> TrackOutput:
    where, on = f"tracker plug-in {name}: update() returned", f"on frame {frame}"
    tid = _whole(track_id)
    if tid is None or not 0 <= tid <= MAX_TRACK_ID:
        raise PluginError(f"{where} track {index + 1} with track_id {track_id!r:.40} {on}; a track "
                          f"needs an integer id from 0 to 2**53 and a box of 4 numbers x1, "
                          f"y1, x2, y2 (px).")
    coords = _numeric_array(box)
    if coords is None or coords.shape != (4,):
        raise PluginError(f"{where} track {tid} with box {box!r:.60} {on}; a track needs an integer "
                          f"id and a box of 4 numbers x1, y1, x2, y2 (px).")
    x1, y1, x2, y2 = (float(v) for v in coords)
    for col, value in zip(("x1", "y1", "x2", "y2"), (x1, y1, x2, y2), strict=True):
        if not np.isfinite(value):
            raise PluginError(f"{where} track {tid} with a non-finite box {col} = {value!r} {on}; "
                              "expected finite pixels.")
    if x2 < x1 or y2 < y1:
        col, lo, hi = ("x2", x1, x2) if x2 < x1 else ("y2", y1, y2)
        raise PluginError(f"{where} track {tid} with box {col} = {hi!r} < {col[0]}1 = {lo!r} {on}; "
                          "expected x1 <= x2 and y1 <= y2.")
    if class_id is None:
        cls = -1
    else:
        cls = _whole(class_id)  # type: ignore[assignment]
        if cls is None or not (cls == -1 or 0 <= cls < len(CLASS_NAMES)):
            raise PluginError(f"{where} track {tid} with class_id {class_id!r:.40} {on}; expected "
                              f"one of the detector's classes ({_CLASSES_TEXT}), -1 or None.")
    return TrackOutput(tid, (x1, y1, x2, y2), cls, ((x1 + x2) / 2, (y1 + y2) / 2), 0, 0,
                       "confirmed", None, (x1, y1, x2 - x1, y2 - y1))


def normalise_tracks(out: object, name: str, frame: int = 0) -> list[TrackOutput]:
    """A tracker plug-in's ``update`` result for ``frame`` (from 1) as TrackOutputs, checked:
    a sequence of objects (or mappings) with ``track_id`` (or ``id``) and ``box`` (xyxy px)
    and optionally ``class_id``, or an ``(M, 5)`` / ``(M, 6)`` array ``id, x1, y1, x2,
    y2[, class]``; ids integral and unique, boxes finite and ordered."""
    where, on = f"tracker plug-in {name}: update() returned", f"on frame {frame}"
    if out is None:
        return []
    if isinstance(out, np.ndarray):
        if out.ndim != 2 or out.shape[1] not in (5, 6) or out.dtype.kind not in "iuf":
            raise PluginError(f"{where} an array of shape {out.shape} ({out.dtype}) {on}; expected "
                              "(M, 5) or (M, 6) numbers id, x1, y1, x2, y2[, class]")
        tracks = [_output(r[0], r[1:5], r[5] if len(r) > 5 else None, name, frame, i)
                  for i, r in enumerate(out.tolist())]
    elif isinstance(out, (str, bytes, dict)) or not hasattr(out, "__iter__"):
        raise PluginError(f"{where} {type(out).__name__} {on}; expected a list of tracks or an "
                          "(M, 5) array")
    else:
        tracks = []
        for i, t in enumerate(out):  # type: ignore[attr-defined]
            if isinstance(t, TrackOutput):
                _output(t.track_id, t.box, t.class_id, name, frame, i)  # checked, kept whole
                tracks.append(t)
            elif isinstance(t, dict):
                tracks.append(_output(t.get("track_id", t.get("id")), t.get("box"),
                                      t.get("class_id"), name, frame, i))
            elif hasattr(t, "box"):
                tracks.append(_output(getattr(t, "track_id", getattr(t, "id", None)), t.box,
                                      getattr(t, "class_id", None), name, frame, i))
            else:
                raise PluginError(f"{where} {type(t).__name__} items {on}; expected objects or "
                                  "dicts with track_id and box, or an (M, 5) array")
    seen: set[int] = set()
    for t in tracks:
        if t.track_id in seen:
            raise PluginError(f"{where} track_id {t.track_id} twice {on}; a track id holds one "
                              "box per frame.")
        seen.add(t.track_id)
    return tracks
