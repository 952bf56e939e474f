"""Tracker parameters; the defaults and ranges are the settings schema's
(:data:`perception.settings.groups.TRACKER`): the closed loop's values, ``min_confidence``
0.3 and ``nn_budget`` 100. The reference application's (deep_sort_app.py: 0.8, unbounded)
are :meth:`TrackerConfig.reference` (the schema's ``reference`` preset).

``max_age`` = 30 as in the deep SORT paper (A_max = 30; the reference code's Tracker
default moved to 70 later).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from perception.settings.groups import TRACKER, check_tracker_fields, tracker_default
from perception.tracking.ground_projection import CameraModel

_BLAS_PINNED: list[object] = []


def pin_blas(threads: int | None) -> None:
    """Limit numpy's and scipy's BLAS pools to ``threads``, once per process
    (``TrackerConfig.blas_threads``; ``None`` leaves them alone)."""
    if threads is None or _BLAS_PINNED:
        return
    from threadpoolctl import threadpool_limits

    _BLAS_PINNED.append(threadpool_limits(limits=threads, user_api="blas"))


def _default(name: str):
    return field(default=tracker_default(name))


@dataclass
class TrackerConfig:
    """Parameters of :class:`perception.tracking.Tracker` (defaults and ranges: the
    schema's ``tracker`` group; a value out of range is an InputError naming the field).

    Attributes:
        min_confidence: detections scoring below are dropped (pre-processing).
        nms_max_overlap: NMS threshold, 1.0 = no suppression (pre-processing).
        min_detection_height: detections lower than this (px) are dropped (pre-processing).
        max_cosine_distance: appearance gate of the matching cascade.
        nn_budget: gallery size per track, ``None`` = unbounded.
        max_age: misses after which a confirmed track is deleted; also the cascade depth.
        n_init: hits for a tentative track to be confirmed.
        max_iou_distance: gate ``1 - IoU`` of the IoU matching stage.
        lambda_motion: λ of the paper's Eq. 7, cost = λ·d_Mahalanobis + (1 − λ)·d_cosine in
            the cascade (both gates still apply); 0 = the reference.
        camera: calibration for ``TrackOutput.ground_xy`` (overridable per ``update``).
        blas_threads: once, at construction, limit numpy/scipy's BLAS to this many threads
            (process-wide; small matrices lose badly to thread contention); None = leave.
    """

    min_confidence: float = _default("min_confidence")
    nms_max_overlap: float = _default("nms_max_overlap")
    min_detection_height: float = _default("min_detection_height")
    max_cosine_distance: float = _default("max_cosine_distance")
    nn_budget: int | None = _default("nn_budget")
    max_age: int = _default("max_age")
    n_init: int = _default("n_init")
    max_iou_distance: float = _default("max_iou_distance")
    lambda_motion: float = 0.0
    camera: CameraModel | None = None
    blas_threads: int | None = 1

    KIND: ClassVar[str] = "deepsort"

    def __post_init__(self) -> None:
        check_tracker_fields(self, self.KIND)

    @classmethod
    def reference(cls, **overrides) -> TrackerConfig:
        """The reference application's parameters (deep_sort_app.py: ``min_confidence``
        0.8, ``nn_budget`` None), the schema's ``reference`` preset, with ``overrides``."""
        return cls(**{**TRACKER.preset("reference"), **overrides})
