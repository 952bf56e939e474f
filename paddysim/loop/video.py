"""Simulator video: the perception drawings of :mod:`perception.annotate` plus the ground
truth (yellow, with ``--draw-gt``)."""

from __future__ import annotations

import cv2
import numpy as np

from perception.annotate import VideoWriter, draw_box, draw_detections, draw_tracks

GT_YELLOW = (255, 220, 0)

__all__ = ["VideoWriter", "draw_detections", "draw_ground_truth", "draw_tracks"]


def draw_ground_truth(img: np.ndarray, gts) -> None:
    """Ground-truth boxes with their ids (yellow)."""
    for g in gts:
        if g.box is None:
            continue
        draw_box(img, g.box, GT_YELLOW, 1)
        x1, y1 = int(g.box[0]), int(g.box[1])
        cv2.putText(img, f"gt{g.actor_id}", (x1, max(10, y1 - 3)), cv2.FONT_HERSHEY_SIMPLEX,
                    0.4, GT_YELLOW, 1, cv2.LINE_AA)
