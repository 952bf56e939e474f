"""Score detectors on a labelled dataset: strict and matched mIoU, precision, recall and
AP@0.5, overall and per class, with the median time per image — the paper's Table 3 when
given the improved and the standard model side by side.

``perception evaluate --weights A.pt [--weights B.pt] --data DIR [--data DIR2] [--json OUT]``
(its parser: :mod:`perception.detector.evaluate_cli`)
(several ``--data`` folders are scored as one pooled set: a 300-image set's height-band
figures move by ±0.03 from one seed to another, so a comparison there wants more images).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from perception.detector.datasets import load_sample, read_datasets
from perception.detector.input_size import parse_input_size
from perception.detector.nms import check_box_merge
from perception.errors import InputError
from perception.fileio import write_json_atomic
from perception.metrics.detection import match_detections, per_height, summarise


def collect(detector, data_dir: str | list[str], max_images: int | None = None
            ) -> tuple[dict[str, np.ndarray], list[float]]:
    """Run ``detector`` over the dataset (or several, pooled in the order given): GT and
    detection rows plus seconds per image."""
    spec = read_datasets(data_dir)
    samples = list(spec.samples)[:max_images] if max_images else list(spec.samples)
    if not samples:
        names = data_dir if isinstance(data_dir, str) else ", ".join(map(str, data_dir))
        raise InputError(f"{names}: the dataset has no images")
    return collect_samples(detector, samples, spec.names)


def collect_samples(detector, samples, names) -> tuple[dict[str, np.ndarray], list[float]]:
    """:func:`collect` over given samples (e.g. a training run's validation split)."""
    gt_f, gt_b, gt_c, det_f, det_b, det_s, det_c, times = [], [], [], [], [], [], [], []
    for i, sample in enumerate(samples, start=1):
        image, boxes = load_sample(sample, names)
        t0 = time.perf_counter()
        dets = detector.detect(image)
        times.append(time.perf_counter() - t0)
        for c, x1, y1, x2, y2 in boxes:
            gt_f.append(i), gt_b.append([x1, y1, x2 - x1, y2 - y1]), gt_c.append(int(c))
        for x1, y1, x2, y2, s, c in dets:
            det_f.append(i), det_b.append([x1, y1, x2 - x1, y2 - y1])
            det_s.append(s), det_c.append(int(c))
    arrays = {"gt_frame": np.array(gt_f, int), "gt_box": np.array(gt_b, float).reshape(-1, 4),
              "gt_class": np.array(gt_c, int), "det_frame": np.array(det_f, int),
              "det_box": np.array(det_b, float).reshape(-1, 4),
              "det_score": np.array(det_s, float), "det_class": np.array(det_c, int)}
    return arrays, times


def score(arrays: dict[str, np.ndarray], class_names: tuple[str, ...]) -> dict:
    """Class-agnostic overall scores, class-aware per-class scores, and class-agnostic
    scores per box-height band of the source image (``per_height``: ``<24``, ``24-64``,
    ``>=64`` px)."""
    a = arrays
    matches = match_detections(a["gt_frame"], a["gt_box"], a["det_frame"], a["det_box"],
                               a["det_score"])
    overall = summarise(matches)
    bands = per_height(matches, a["gt_box"][:, 3], a["det_box"][:, 3])
    per_class = {}
    for cid, name in enumerate(class_names):
        g, d = a["gt_class"] == cid, a["det_class"] == cid
        per_class[name] = summarise(match_detections(a["gt_frame"][g], a["gt_box"][g],
                                                     a["det_frame"][d], a["det_box"][d],
                                                     a["det_score"][d]))
    return {**overall, "per_class": per_class, "per_height": bands}


def time_per_image(detector, data_dir: str | list[str], images: int = 60, conf_threshold: float = 0.3
                   ) -> float:
    """Median ms per image at the operating threshold (the scores above use a low one so
    that AP sees the whole curve; an untrained model's flood of weak boxes would otherwise
    time NMS, not the network)."""
    spec = read_datasets(data_dir)
    saved, detector.conf_threshold = detector.conf_threshold, conf_threshold
    try:
        times = []
        for sample in list(spec.samples)[:images]:
            image, _ = load_sample(sample, spec.names)
            t0 = time.perf_counter()
            detector.detect(image)
            times.append(time.perf_counter() - t0)
    finally:
        detector.conf_threshold = saved
    return 1000 * float(np.median(times[3:] if len(times) > 6 else times))


def evaluate(detector, data_dir: str | list[str], max_images: int | None = None) -> dict:
    arrays, times = collect(detector, data_dir, max_images)
    ms = time_per_image(detector, data_dir)
    return {"config": detector.config_name, "precision": detector.precision,
            "input_size": [detector.input_size, detector.input_height],
            "images": len(times),
            "ms_per_image": round(ms, 2), "fps": round(1000 / ms, 2),
            **score(arrays, tuple(detector.class_names))}


def main(args: argparse.Namespace) -> int:
    from perception.build import detector_runtime, onnx_yolo
    from perception.detector import Detector
    from perception.detector.detector import check_precision

    runtime = "onnxruntime" if args.precision == "int8" else getattr(args, "runtime", "torch")
    runtime = detector_runtime(runtime, args.precision)
    precision = args.precision if runtime == "onnxruntime" else \
        check_precision(args.precision, "--precision")
    check_box_merge(args.box_merge, "--box-merge")
    size = parse_input_size(args.img_size) if args.img_size is not None else (None, None)
    results = []
    for path in args.weights:
        if runtime == "onnxruntime":
            cfg = {"conf_threshold": args.conf_threshold, "nms_iou": 0.45,
                   "threads": args.threads, "box_merge": args.box_merge}
            det = onnx_yolo(Path(path), cfg, precision, None if size[0] is None else size)
        else:
            det = Detector.from_weights(path, threads=args.threads,
                                        conf_threshold=args.conf_threshold,
                                        precision=precision, box_merge=args.box_merge,
                                        input_size=size[0], input_height=size[1])
        data = args.data[0] if len(args.data) == 1 else args.data
        results.append({"weights": path, "data": args.data, "runtime": runtime,
                        **evaluate(det, data, args.max_images)})
    print(f"{'config':<20} {'mIoU':>6} {'matched':>8} {'AP50':>6} {'AP50 pers':>9} "
          f"{'AP50 buff':>9} {'FPS':>7}")
    for r in results:
        pc = r["per_class"]
        print(f"{r['config']:<20} {r['mIoU']:6.3f} {r['mIoU_matched']:8.3f} {r['AP50']:6.3f} "
              f"{pc['person']['AP50']:9.3f} {pc['water_buffalo']['AP50']:9.3f} {r['fps']:7.1f}")
        bands = "  ".join(f"{k}: AP50 {v['AP50']:.3f} matched {v['mIoU_matched']:.3f} "
                          f"recall {v['recall']:.3f}" for k, v in r["per_height"].items())
        print(f"{'  by height':<20} {bands}")
    out = {"results": results}
    if len(results) == 2:
        out["speed_ratio_second_over_first"] = round(results[0]["ms_per_image"] /
                                                     results[1]["ms_per_image"], 3)
        out["mIoU_difference_second_minus_first"] = round(results[1]["mIoU"] -
                                                          results[0]["mIoU"], 4)
    if args.json_out:
        write_json_atomic(args.json_out, out)
    return 0
