"""Tracking and detection metrics over plain arrays, equal to TrackEval's on the same data.

Small metric classes in TrackEval's style (:class:`CLEAR`, :class:`Identity`, :class:`HOTA`)
read a :class:`Sequence`; :func:`score_files` / :func:`score_arrays` score MOTChallenge files
or rows end to end, with don't-care ground truth and per-class / per-distance breakdowns.
Nothing here imports the simulator.
"""

from perception.boxes import iou_xywh as box_iou_xywh
from perception.metrics.clear import CLEAR
from perception.metrics.detection import average_precision, match_detections, summarise
from perception.metrics.hota import HOTA
from perception.metrics.identity import Identity
from perception.metrics.score import evaluate_sequence, score_arrays, score_files
from perception.metrics.sequence import Sequence, build_sequence, dont_care_keep
from perception.mot_io import MotRows, read_dets, read_gt, read_mot, read_tracks

__all__ = [
    "CLEAR", "HOTA", "Identity", "MotRows", "Sequence", "average_precision", "box_iou_xywh",
    "build_sequence", "dont_care_keep", "evaluate_sequence", "match_detections", "read_dets",
    "read_gt", "read_mot", "read_tracks", "score_arrays", "score_files", "summarise",
]
