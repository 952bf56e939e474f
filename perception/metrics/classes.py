"""Object classes in files, and giving class-less hypotheses the class of what they cover.

MOTChallenge files number classes from 1: 1 ``person``, 2 ``water_buffalo``. Our
``det.txt`` and ``tracks.txt`` write -1 there, so per-class scores need a class for each
hypothesis: :func:`attribute_by_overlap` gives a track (or a detection) the class of the
ground truth it overlaps most, summed over its frames; one that overlaps no ground truth stays
unassigned (0) and is scored as a false positive in every class.
"""

from __future__ import annotations

import numpy as np

from perception.boxes import iou_xywh
from perception.metrics.sequence import frame_pairs

CLASS_NAMES: dict[int, str] = {1: "person", 2: "water_buffalo"}
"""File class id -> name."""
UNASSIGNED = 0
"""Class of a hypothesis with no class of its own and no overlap with ground truth."""


def has_classes(cls: np.ndarray) -> bool:
    """True when hypotheses carry classes of their own (any value among ``CLASS_NAMES``)."""
    return bool(np.isin(np.asarray(cls), list(CLASS_NAMES)).any())


def attribute_by_overlap(
    gt_frames: np.ndarray,
    gt_boxes: np.ndarray,
    gt_classes: np.ndarray,
    hyp_frames: np.ndarray,
    hyp_boxes: np.ndarray,
    hyp_groups: np.ndarray,
) -> np.ndarray:
    """The class of each hypothesis row, taken from the GT it overlaps.

    For every group (a track id, or one detection per group), the score of class ``c`` is the
    sum over its rows of the largest IoU with a GT box of class ``c`` in that frame; the group
    takes the best-scoring class (ties: the lower class id), or :data:`UNASSIGNED` if all are 0.

    Args:
        gt_frames: ``(G,)`` int frames from 1; gt_boxes: ``(G, 4)`` px ``x, y, w, h``.
        gt_classes: ``(G,)`` int class ids (keys of :data:`CLASS_NAMES`).
        hyp_frames: ``(H,)`` int; hyp_boxes: ``(H, 4)`` px; hyp_groups: ``(H,)`` int group keys.

    Returns:
        ``(H,)`` int class id per hypothesis row.
    """
    gt_frames = np.asarray(gt_frames, dtype=np.int64)
    hyp_frames = np.asarray(hyp_frames, dtype=np.int64)
    gt_classes = np.asarray(gt_classes, dtype=np.int64)
    class_ids = np.array(sorted(CLASS_NAMES))
    keys, group = np.unique(np.asarray(hyp_groups), return_inverse=True)
    score = np.zeros((len(keys), len(class_ids)))
    for g, h in frame_pairs(gt_frames, hyp_frames):
        iou = iou_xywh(gt_boxes[g], hyp_boxes[h])
        for c, cid in enumerate(class_ids):
            of_class = gt_classes[g] == cid
            if of_class.any():
                np.add.at(score[:, c], group[h], iou[of_class].max(axis=0))
    best = class_ids[np.argmax(score, axis=1)]
    best[score.max(axis=1, initial=0.0) <= 0.0] = UNASSIGNED
    return best[group]
