"""deep SORT (Wojke et al. 2017) as the paper's section 2.3.2 uses it, written here.

Public API::

    from perception.tracking import Tracker, TrackerConfig, TrackOutput
    from perception.tracking import HistogramEncoder, AppearanceEncoder, CameraModel
    from perception.tracking import preprocess

``AppearanceEncoder`` (torch) is imported lazily, so the tracker alone does not load torch.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from perception.appearance.histogram import HistogramEncoder
from perception.tracking.config import TrackerConfig
from perception.tracking.ground_projection import CameraModel
from perception.tracking.preprocessing import non_max_suppression, preprocess
from perception.tracking.track import TrackOutput, TrackState
from perception.tracking.tracker import Tracker

if TYPE_CHECKING:
    from perception.appearance.encoder import AppearanceEncoder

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


def __getattr__(name: str) -> Any:
    if name == "AppearanceEncoder":
        from perception.appearance.encoder import AppearanceEncoder

        return AppearanceEncoder
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
