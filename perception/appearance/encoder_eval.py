"""``perception evaluate-encoder``: re-identification scores and cost of descriptors.

Each crop is described the way the tracker describes a detection: the descriptor gets
the crop image and the object's box in it (``boxes.txt`` beside the crops, as
``paddysim dataset --crops`` writes it: ``FILE x1 y1 x2 y2`` px; without it, the whole
crop). The CNN widens the box to its 1:2 input, the colour histogram reads the box
only. Scores: :mod:`perception.appearance.reid_eval`, in the scene gallery (look-alikes)
and against all crops. Cost: milliseconds to describe 10 boxes in one 640 × 480 frame
(the tracker's call), median of ``repeats``. Its parser:
:mod:`perception.appearance.encoder_eval_cli`.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from perception.appearance.encoder_train import CropIndex, index_crops, read_rgb
from perception.appearance.reid_eval import reid_scores
from perception.errors import InputError
from perception.fileio import write_json_atomic


def _boxes(folder: Path) -> dict[str, list[float]]:
    path = folder / "boxes.txt"
    if not path.is_file():
        return {}
    out = {}
    for n, line in enumerate(path.read_text().splitlines(), 1):
        parts = line.split()
        if not parts:
            continue
        try:
            if len(parts) != 5:
                raise ValueError
            out[parts[0]] = [float(v) for v in parts[1:]]
        except ValueError:
            raise InputError(f"{path}, line {n}: expected 'FILE x1 y1 x2 y2', got {line!r}") \
                from None
    return out


def read_crops(index: CropIndex) -> tuple[list[np.ndarray], np.ndarray]:
    """The index's crop images (RGB uint8, each its own size) and ``(N, 4)`` object boxes
    in them (from each folder's ``boxes.txt``; the whole crop where it has none)."""
    images, boxes = [], []
    known: dict[Path, dict[str, list[float]]] = {}
    for f in index.files:
        if f.parent not in known:
            known[f.parent] = _boxes(f.parent)
        img = read_rgb(f)
        images.append(img)
        h, w = img.shape[:2]
        boxes.append(known[f.parent].get(f.name, [0.0, 0.0, float(w), float(h)]))
    return images, np.array(boxes, dtype=np.float64).reshape(-1, 4)


def describe_all(describe, images: list[np.ndarray], boxes: np.ndarray) -> np.ndarray:
    """``(N, D)`` descriptors, one call per crop; ``describe`` None = a constant one."""
    if describe is None:
        return np.ones((len(images), 1))
    return np.concatenate([np.asarray(describe(im, b[None]), dtype=np.float64)
                           for im, b in zip(images, boxes, strict=True)])


def ms_per_ten(describe, images: list[np.ndarray], boxes: np.ndarray,
               repeats: int = 30) -> float:
    """Median ms to describe 10 of the crops pasted into one 640 × 480 frame."""
    if describe is None:
        return 0.0
    frame = np.full((480, 640, 3), 90, dtype=np.uint8)
    placed = []
    for k in range(10):
        im = images[k % len(images)]
        h, w = min(im.shape[0], 240), min(im.shape[1], 64)
        x0, y0 = 64 * k, 240 * (k % 2)
        frame[y0:y0 + h, x0:x0 + w] = im[:h, :w]
        b = boxes[k % len(images)]
        placed.append([x0 + min(b[0], w - 1), y0 + min(b[1], h - 1), x0 + min(b[2], w),
                       y0 + min(b[3], h)])
    placed_arr = np.array(placed)
    describe(frame, placed_arr)  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        describe(frame, placed_arr)
        times.append((time.perf_counter() - t0) * 1e3)
    return float(statistics.median(times))


def evaluate_encoders(crops: str | Path, kinds: list[str], min_gap: int = 2,
                      threads: int = 1, runtime: str = "torch") -> list[dict]:
    """Scores and cost of each encoder kind (``cnn``, ``cnn:FILE``, ``histogram``,
    ``constant``, ``python:…``) on the crops folder; ``runtime``: the CNN's
    (``encoder.runtime``)."""
    from perception.build import build_encoder

    data = index_crops(crops)
    images, boxes = read_crops(data)
    rows = []
    for kind in kinds:
        name, _, weights = kind.partition(":") if kind.startswith("cnn:") else (kind, "", "")
        describe, label = build_encoder({"kind": name, "weights": weights or None,
                                         "threads": threads, "runtime": runtime,
                                         "options": {}})
        feats = describe_all(describe, images, boxes)
        norms = np.linalg.norm(feats, axis=1, keepdims=True)
        feats = feats / np.maximum(norms, 1e-12)
        group = reid_scores(feats, data.labels, data.groups, data.frames, min_gap)
        every = reid_scores(feats, data.labels, data.groups, data.frames, min_gap, scope="all")
        rows.append({"encoder": kind, "name": label, "scene": group, "all": every,
                     "ms_per_10_crops": ms_per_ten(describe, images, boxes)})
    return rows


def main(args: argparse.Namespace) -> int:
    if not Path(args.crops).is_dir():
        raise InputError(f"--crops {args.crops}: no such folder.")
    if args.min_gap < 0:
        raise InputError(f"--min-gap must be 0 or more, got {args.min_gap}.")
    rows = evaluate_encoders(args.crops, args.encoder or ["cnn", "histogram", "constant"],
                             args.min_gap, args.threads, getattr(args, "runtime", "torch"))
    print(f"{'encoder':<40} {'scene rank-1':>12} {'scene mAP':>9} {'all rank-1':>10} "
          f"{'all mAP':>8} {'ms/10':>6}")
    for r in rows:
        print(f"{r['encoder']:<40} {r['scene']['rank1']:12.3f} {r['scene']['mAP']:9.3f} "
              f"{r['all']['rank1']:10.3f} {r['all']['mAP']:8.3f} {r['ms_per_10_crops']:6.2f}")
    if args.json_out:
        write_json_atomic(args.json_out, {"crops": str(args.crops), "min_gap": args.min_gap,
                                          "results": rows})
    return 0

