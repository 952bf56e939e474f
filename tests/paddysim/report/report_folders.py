"""Hand-made output folders for the report tests (no rendering): a run of four frames
with one actor, a suite of two such runs, a detection-area map."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

# actor 1 over four frames: distance 10, 8, 6, 7 m; detected from frame 2; track 5 on
# frames 1-2, track 9 on frames 3-4 (one ID switch, at frame 3)
BOXES = [[10, 10, 30, 50], [12, 10, 32, 50], [14, 10, 34, 50], [16, 10, 36, 50]]
DISTANCES = [10.0, 8.0, 6.0, 7.0]
TRACK_IDS = [5, 5, 9, 9]


def _xywh(b: list[float]) -> str:
    return f"{b[0]:.2f},{b[1]:.2f},{b[2] - b[0]:.2f},{b[3] - b[1]:.2f}"


def make_run(folder: Path, scenario: str = "crossing_farmer") -> Path:
    folder.mkdir(parents=True)
    report = {"scenario": scenario, "seed": 7, "frames": 4,
              "timing": {"e2e_fps": 12.5, "render_fps": 30.0, "detect_ms": 4.0,
                         "main_ms": {"source": 20.0, "perception": 5.0}},
              "perception": {"detector": "oracle", "encoder": "none", "tracker": "deepsort"},
              "tracking": {"MOTA": 0.5, "IDF1": 0.5, "HOTA": 0.5, "IDSW": 1},
              "detection": {"mIoU": 0.75, "AP50": 0.75, "per_class": {"person": {"mIoU": 0.75}}},
              "warnings": [], "plots": ["iou_per_frame.png"]}
    (folder / "report.json").write_text(json.dumps(report))
    (folder / "scenario.yaml").write_text("camera:\n  width: 64\n  height: 48\n")
    gt = [{"frame": f + 1, "actor_id": 1, "class_name": "person", "visible_box": b,
           "distance": d} for f, (b, d) in enumerate(zip(BOXES, DISTANCES, strict=True))]
    (folder / "gt.jsonl").write_text("".join(json.dumps(r) + "\n" for r in gt))
    (folder / "det.txt").write_text("".join(f"{f + 1},-1,{_xywh(b)},0.9,1,-1,-1\n"
                                            for f, b in enumerate(BOXES) if f >= 1))
    (folder / "tracks.txt").write_text("".join(f"{f + 1},{i},{_xywh(b)},1,-1,-1,-1\n"
                                               for f, (b, i) in enumerate(
                                                   zip(BOXES, TRACK_IDS, strict=True))))
    png = np.zeros((20, 30, 3), np.uint8)
    png[:, :, 1] = 200
    cv2.imwrite(str(folder / "iou_per_frame.png"), png)
    return folder


def make_suite(folder: Path) -> Path:
    folder.mkdir(parents=True)
    make_run(folder / "crossing_farmer")
    make_run(folder / "buffalo_herd", "buffalo_herd")
    figures = {"mIoU": 0.75, "IDSW": 1, "FPS": 12.5}
    summary = {"passed": False, "scenarios": [
        {"name": "crossing_farmer", "passed": True, "seconds": 3.0, "error": None,
         "checks": [{"key": "tracking.IDSW", "bounds": {"max": 1}, "value": 1,
                     "passed": True}], "figures": figures},
        {"name": "buffalo_herd", "passed": False, "seconds": 4.0, "error": None,
         "checks": [{"key": "detection.mIoU", "bounds": {"min": 0.8}, "value": 0.75,
                     "passed": False}], "figures": figures}],
        "combined": {"mIoU": None, "IDSW": 2, "FPS": None},
        "mean of scenarios": {"mIoU": 0.75, "IDSW": 1.0, "FPS": 12.5}}
    (folder / "summary.json").write_text(json.dumps(summary))
    return folder


def make_detection_area(folder: Path) -> Path:
    folder.mkdir(parents=True)
    doc = {"format": 1, "settings": {"targets": ["farmer_standing"], "trials": 2},
           "grid": {"x": [0, 30], "y": [-8, 8], "cell": 1.0},
           "counts": {"cells": 2, "trials": 4},
           "zones": {"cover": 0.99, "note": "a note",
                     "targets": [{"target": "farmer_standing", "stop_zone_coverage": 0.5}]},
           "cells": [{"x": 0.5, "y": 0.5, "target": "farmer_standing", "p": 1.0},
                     {"x": 1.5, "y": 0.5, "target": "farmer_standing", "p": 0.5}]}
    (folder / "detection_area.json").write_text(json.dumps(doc))
    cv2.imwrite(str(folder / "heatmap_farmer_standing.png"), np.zeros((10, 10, 3), np.uint8))
    return folder


def make_benchmark(folder: Path) -> Path:
    """A benchmark folder shaped as ``paddysim benchmark`` writes it (two cases)."""
    folder.mkdir(parents=True)
    (folder / "thumbnails").mkdir()
    thumb = np.zeros((270, 360, 3), np.uint8)
    thumb[100:200, 150:200] = (0, 220, 255)
    cv2.imwrite(str(folder / "thumbnails" / "crossing_near_mid-seed1.jpg"), thumb)
    episodes = [{"case": "crossing_near_mid", "seed": 0, "status": "ok", "collision": False,
                 "contact": False, "min_distance_m": 1.2, "thumbnail": None},
                {"case": "crossing_near_mid", "seed": 1, "status": "ok", "collision": False,
                 "contact": True, "min_distance_m": 0.0,
                 "thumbnail": "crossing_near_mid-seed1.jpg"}]
    doc = {"benchmark": "v1", "policy": "stop_until_clear", "obs": "ground_truth",
           "perception": {}, "seeds": [0, 1], "latency": {"setting": "auto", "latency_ms": 0.0},
           "overall": {"score": 0.875, "safety": 1.0, "collisions": 0},
           "by_condition": {"noon": {"cases": 1, "episodes": 2, "recall": 0.75,
                                     "first_detection_range_m": 11.5,
                                     "collision_rate": 0.0}},
           "episodes": 2, "failed": 0,
           "cases": {"crossing_near_mid": {"kind": "hazard", "episodes": 2,
                                           "collision_rate": 0.0, "per_episode": episodes},
                     "free_empty_field": {"kind": "hazard_free", "episodes": 1,
                                          "needless_stop_rate": 0.0, "per_episode": []}}}
    (folder / "benchmark.json").write_text(json.dumps(doc))
    (folder / "summary.md").write_text("# Hazard benchmark v1\n")
    return folder
