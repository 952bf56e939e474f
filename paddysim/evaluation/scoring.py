"""Score a closed-loop run: the simulator's ground truth against the detections and the
tracks, with the same TrackEval-equal metrics ``paddysim score`` uses, plus two plots
(per-frame IoU, track timeline)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from perception.metrics import score_arrays
from perception.metrics.detection import match_detections
from perception.metrics.score import MIN_HEIGHT, MIN_VISIBILITY, gt_classes_and_care
from perception.mot_io import rows_from_array


class RunRecorder:
    """Collects per-frame ground truth, detections and tracks as MOTChallenge rows."""

    def __init__(self) -> None:
        self.gt: list[list[float]] = []
        self.distances: list[float] = []
        self.dets: list[list[float]] = []
        self.tracks: list[list[float]] = []
        self.frames = 0

    def add(self, frame_no: int, gts: list, detections: np.ndarray, tracks: list) -> None:
        self.frames = max(self.frames, frame_no)
        for g in gts:
            if g.box is None:
                continue
            x1, y1, x2, y2 = g.box
            self.gt.append([frame_no, g.actor_id, x1, y1, x2 - x1, y2 - y1, 1, g.class_id + 1,
                            g.visibility])
            self.distances.append(g.distance)
        for d in detections:
            self.dets.append([frame_no, -1, d[0], d[1], d[2] - d[0], d[3] - d[1], d[4], -1])
        for t in tracks:
            x1, y1, x2, y2 = t.box
            self.tracks.append([frame_no, t.track_id, x1, y1, x2 - x1, y2 - y1, 1, -1])

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        gt = np.array(self.gt, float).reshape(-1, 9)
        dets = np.array(self.dets, float).reshape(-1, 8)
        tracks = np.array(self.tracks, float).reshape(-1, 8)
        return gt, dets, tracks


def score_run(rec: RunRecorder, min_visibility: float = MIN_VISIBILITY,
              min_height: float = MIN_HEIGHT,
              with_tracks: bool = True) -> dict:
    """``{"detection": {...}, "tracking": {...}}`` for the recorded run."""
    gt, dets, tracks = rec.arrays()
    result = score_arrays(rows_from_array(gt, "gt", "gt.txt"),
                          rows_from_array(tracks, "tracks", "tracks.txt"),
                          rows_from_array(dets, "dets", "det.txt"),
                          min_visibility=min_visibility, min_height=min_height,
                          distances=np.array(rec.distances, float))
    if not with_tracks:
        result.pop("tracking", None)
    return result


def per_frame_iou(rec: RunRecorder, min_visibility: float, min_height: float) -> np.ndarray:
    """(frames,) mean strict IoU of the counted ground truth per frame (NaN: none)."""
    gt, dets, _ = rec.arrays()
    out = np.full(rec.frames, np.nan)
    if not len(gt):
        return out
    rows, det = rows_from_array(gt, "gt", "gt.txt"), rows_from_array(dets, "dets", "det.txt")
    _, care = gt_classes_and_care(rows, min_visibility, min_height)
    m = match_detections(rows.frame, rows.box, det.frame, det.box, det.conf)
    frames = rows.frame[care] - 1
    sums = np.bincount(frames, m.gt_strict_iou[care], minlength=rec.frames)
    counts = np.bincount(frames, minlength=rec.frames)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return out


def write_plots(rec: RunRecorder, out_dir: Path, min_visibility: float, min_height: float
                ) -> list[str]:
    """``iou_per_frame.png`` and ``track_timeline.png``; returns the file names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    iou = per_frame_iou(rec, min_visibility, min_height)
    fig, ax = plt.subplots(figsize=(8, 3))
    ax.plot(np.arange(1, len(iou) + 1), iou, color="tab:blue", lw=1.2)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("frame")
    ax.set_ylabel("mean IoU (strict)")
    ax.set_title("Detection IoU per frame")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out_dir / "iou_per_frame.png", dpi=100)
    plt.close(fig)
    names.append("iou_per_frame.png")
    _, _, tracks = rec.arrays()
    gt, _, _ = rec.arrays()
    fig, ax = plt.subplots(figsize=(8, 3))
    if len(gt):
        ax.scatter(gt[:, 0], gt[:, 1] - 0.15, s=4, color="gold", label="ground-truth id")
    if len(tracks):
        ax.scatter(tracks[:, 0], tracks[:, 1] + 0.15, s=4, color="black", label="track id")
    ax.set_xlabel("frame")
    ax.set_ylabel("id")
    ax.set_title("Track timeline")
    if len(gt) or len(tracks):
        ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out_dir / "track_timeline.png", dpi=100)
    plt.close(fig)
    names.append("track_timeline.png")
    return names
