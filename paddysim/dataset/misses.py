"""Where a detector misses on a ``paddysim dataset`` folder: recall and box fit per class,
split by what the simulator knows of each object and an image cannot tell the detector.

``perception evaluate`` scores any labelled folder, so it sees only boxes. A paddysim
folder also records, per label (``meta/episode-*.json``), the object's visibility (seen /
silhouette pixels), truncation, posture and distance. Splitting recall by these says
whether misses are objects hidden behind others, small far ones, or one posture, which
tells a training change what it can hope to fix.

Matching is per image and class, greedy by IoU (highest first), one detection per object,
at IoU ≥ 0.5 and the detector's confidence threshold. ``recall`` is matched objects /
objects; ``mIoU_matched`` the mean IoU of the matched pairs.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from perception.boxes import iou_xyxy
from perception.errors import InputError
from perception.metrics.matching import match_boxes

HEIGHT_BANDS = {"<24": (0.0, 24.0), "24-64": (24.0, 64.0), ">=64": (64.0, float("inf"))}
VISIBILITY_BANDS = {"0.25-0.5": (0.0, 0.5), "0.5-0.75": (0.5, 0.75), ">=0.75": (0.75, 1.01)}
MATCH_IOU = 0.5


def read_records(data_dir: str | Path) -> list[tuple[Path, list[dict]]]:
    """``[(image path, its label dicts)]`` from a folder's ``meta/episode-*.json``, in order."""
    root = Path(data_dir)
    metas = sorted((root / "meta").glob("episode-*.json"))
    if not metas:
        raise InputError(f"{root}: no meta/episode-*.json; this works on folders written by "
                         "`paddysim dataset`, whose labels record visibility and posture.")
    records = []
    for meta in metas:
        try:
            episode = json.loads(meta.read_text())
            records += [(root / im["file"], list(im["labels"])) for im in episode["images"]]
        except (json.JSONDecodeError, KeyError, TypeError) as err:
            raise InputError(f"{meta}: not a paddysim episode record ({err!r}).") from None
    return records


def match_image(gt: np.ndarray, dets: np.ndarray) -> np.ndarray:
    """IoU of each object's matched detection (0 when unmatched), greedy by IoU.

    gt: ``(G, 5)`` class, x1, y1, x2, y2; dets: ``(D, 6)`` x1, y1, x2, y2, score, class.
    """
    out = np.zeros(len(gt))
    for cls in np.unique(gt[:, 0]) if len(gt) else ():
        gi = np.flatnonzero(gt[:, 0] == cls)
        di = np.flatnonzero(dets[:, 5] == cls) if len(dets) else np.zeros(0, int)
        if not len(di):
            continue
        iou = iou_xyxy(gt[gi, 1:5], dets[di, :4])
        rows, cols = match_boxes(iou, MATCH_IOU, method="greedy")
        out[gi[rows]] = iou[rows, cols]
    return out


def object_rows(records: Iterable[tuple[Path, list[dict]]],
                detect: Callable[[Path], np.ndarray]) -> list[dict]:
    """One row per labelled object: its record fields plus ``iou`` of its match (0 if none).

    ``detect(image path)`` returns ``(D, 6)`` detections of that image.
    """
    rows = []
    for path, labels in records:
        gt = np.array([[lb["class_id"], lb["x1"], lb["y1"], lb["x2"], lb["y2"]] for lb in labels],
                      float).reshape(-1, 5)
        ious = match_image(gt, np.asarray(detect(path), float).reshape(-1, 6))
        rows += [{**lb, "height": lb["y2"] - lb["y1"], "iou": float(i)}
                 for lb, i in zip(labels, ious, strict=True)]
    return rows


def _cell(rows: list[dict]) -> dict:
    iou = np.array([r["iou"] for r in rows], float)
    hit = iou >= MATCH_IOU
    return {"n": len(rows), "recall": round(float(hit.mean()), 4) if len(rows) else None,
            "mIoU_matched": round(float(iou[hit].mean()), 4) if hit.any() else None}


def _banded(rows: list[dict], key: str, bands: dict[str, tuple[float, float]]) -> dict:
    return {name: _cell([r for r in rows if lo <= r[key] < hi]) for name, (lo, hi) in bands.items()}


def summarise(rows: list[dict], class_names: tuple[str, ...]) -> dict:
    """Per class: overall, ``by_height`` (px), ``by_visibility``, ``by_posture``,
    ``truncated``, and ``clear`` (≥ 24 px tall and at least half visible)."""
    out = {}
    for cid, name in enumerate(class_names):
        mine = [r for r in rows if r["class_id"] == cid]
        postures = sorted({str(r.get("posture")) for r in mine})
        out[name] = {
            **_cell(mine),
            "by_height": _banded(mine, "height", HEIGHT_BANDS),
            "by_visibility": _banded(mine, "visibility", VISIBILITY_BANDS),
            "by_posture": {p: _cell([r for r in mine if str(r.get("posture")) == p])
                           for p in postures},
            "truncated": _cell([r for r in mine if r.get("truncated")]),
            "clear": _cell([r for r in mine if r["height"] >= 24 and r["visibility"] >= 0.5]),
        }
    return out
