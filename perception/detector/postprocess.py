"""Decoded YOLO rows of one image → its final boxes: score threshold, class-aware NMS and
the map back to the image's pixels. Torch-free, so that the onnxruntime detector runs
without loading torch."""

from __future__ import annotations

import numpy as np

from perception.detector.letterbox import unletterbox_boxes
from perception.detector.nms import batched_nms, merge_clusters


def postprocess(pred: np.ndarray, info: object, conf_threshold: float, nms_iou: float,
                max_detections: int, box_merge: float = 0.0) -> np.ndarray:
    """One image's decoded rows ``(N, 5 + C)`` (x1, y1, x2, y2, objectness, class
    probabilities; input pixels) → ``(K, 6)`` float32 x1, y1, x2, y2, score, class in the
    original image's pixels: score = objectness × class probability, kept at or above
    ``conf_threshold``, class-aware NMS at ``nms_iou``, at most ``max_detections``. With
    ``box_merge`` > 0 each kept box becomes the score²-weighted mean of the boxes of its
    class overlapping it by more than that IoU (:func:`~perception.detector.nms.merge_clusters`);
    scores are unchanged. ``info`` is the image's :class:`~perception.detector.letterbox.LetterboxInfo`."""
    cls_scores = pred[:, 5:] * pred[:, 4:5]
    classes = cls_scores.argmax(axis=1)
    scores = cls_scores[np.arange(len(pred)), classes]
    keep = scores >= conf_threshold
    boxes, scores, classes = pred[keep, :4], scores[keep], classes[keep]
    idx = batched_nms(boxes, scores, classes, nms_iou)[:max_detections]
    kept = merge_clusters(boxes, scores, classes, idx, box_merge) if box_merge > 0 else boxes[idx]
    out = np.zeros((len(idx), 6), dtype=np.float32)
    out[:, :4] = unletterbox_boxes(kept, info)  # type: ignore[arg-type]
    out[:, 4] = scores[idx]
    out[:, 5] = classes[idx]
    return out
