"""deep SORT (Wojke et al. 2017) as the paper's section 2.3.2 uses it, written here.

Public API::

    from perception.tracking import Tracker, TrackerConfig, TrackOutput
    from perception.tracking import HistogramEncoder, AppearanceEncoder, CameraModel
    from perception.tracking import preprocess

Every name is imported on first access, so the package itself is light (no numpy: the
``perception track`` parser is built from it) and the tracker alone does not load torch
(``AppearanceEncoder``).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from perception.appearance.encoder import AppearanceEncoder
    from perception.appearance.histogram import HistogramEncoder
    from perception.tracking.config import TrackerConfig
    from perception.tracking.ground_projection import CameraModel
    from perception.tracking.preprocessing import non_max_suppression, preprocess
    from perception.tracking.track import TrackOutput, TrackState
    from perception.tracking.tracker import Tracker

__all__ = [
    "AppearanceEncoder",
    "CameraModel",
    "HistogramEncoder",
    "TrackOutput",
    "TrackState",
    "Tracker",
    "TrackerConfig",
    "non_max_suppression",
    "preprocess",
]

_WHERE = {
    "AppearanceEncoder": "perception.appearance.encoder",
    "CameraModel": "perception.tracking.ground_projection",
    "HistogramEncoder": "perception.appearance.histogram",
    "TrackOutput": "perception.tracking.track",
    "TrackState": "perception.tracking.track",
    "Tracker": "perception.tracking.tracker",
    "TrackerConfig": "perception.tracking.config",
    "non_max_suppression": "perception.tracking.preprocessing",
    "preprocess": "perception.tracking.preprocessing",
}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        value = getattr(importlib.import_module(_WHERE[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
