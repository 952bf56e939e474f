"""Tracker parameters; the defaults are the reference application's (deep_sort_app.py).

Choices where the reference is ambiguous (documented in docs and the CLI help):
``max_age`` = 30 as in the deep SORT paper (A_max = 30; the reference code's Tracker
default moved to 70 later) and ``nn_budget`` = None (deep_sort_app.py's default; its
README's example command passes 100).
"""

from __future__ import annotations

from dataclasses import dataclass

from perception.tracking.ground_projection import CameraModel

_BLAS_PINNED: list[object] = []


def pin_blas(threads: int | None) -> None:
    """Limit numpy's and scipy's BLAS pools to ``threads``, once per process
    (``TrackerConfig.blas_threads``; ``None`` leaves them alone)."""
    if threads is None or _BLAS_PINNED:
        return
    from threadpoolctl import threadpool_limits

    _BLAS_PINNED.append(threadpool_limits(limits=threads, user_api="blas"))


def check_at_least(name: str, value: float | None, low: float, none_ok: bool = False) -> None:
    """``ValueError`` unless ``value >= low`` (or ``None`` where ``none_ok``)."""
    if value is None and none_ok:
        return
    if value is None or value < low:
        raise ValueError(f"{name} must be >= {low:g}{' or None' if none_ok else ''}, got {value}")


def check_unit(name: str, value: float) -> None:
    """``ValueError`` unless ``0 <= value <= 1``."""
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"{name} must be in [0, 1], got {value}")


@dataclass
class TrackerConfig:
    """Parameters of :class:`perception.tracking.Tracker`.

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

    min_confidence: float = 0.8
    nms_max_overlap: float = 1.0
    min_detection_height: float = 0.0
    max_cosine_distance: float = 0.2
    nn_budget: int | None = None
    max_age: int = 30
    n_init: int = 3
    max_iou_distance: float = 0.7
    lambda_motion: float = 0.0
    camera: CameraModel | None = None
    blas_threads: int | None = 1

    def __post_init__(self) -> None:
        check_at_least("max_age", self.max_age, 1)
        check_at_least("n_init", self.n_init, 1)
        check_at_least("nn_budget", self.nn_budget, 1, none_ok=True)
        check_unit("lambda_motion", self.lambda_motion)
