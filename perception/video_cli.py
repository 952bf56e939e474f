"""`perception track-video VIDEO|CAMERA [--weights FILE] [--out DIR] [--gt GT]`.

The same detector + appearance + deep SORT stack as the simulator's closed loop, on real
footage: writes ``video.mp4`` (the paper's colours), ``tracks.txt`` and ``det.txt``
(MOTChallenge) and, with ``--gt``, ``report.json`` with the scores.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import cv2

from perception import annotate, assets
from perception.errors import InputError
from perception.fileio import write_text_atomic


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("track-video", help="detect and track on a video or a camera")
    p.add_argument("source", help="a video file, or a camera index such as 0")
    p.add_argument("--weights", default=None, help="detector weights (default: shipped)")
    p.add_argument("--encoder-weights", default=None,
                   help="appearance encoder (default: shipped; colour histogram if absent)")
    p.add_argument("--out", default="track-video-out", help="output folder")
    p.add_argument("--gt", default=None, help="MOTChallenge gt.txt to score against")
    p.add_argument("--conf-threshold", type=float, default=0.3)
    p.add_argument("--min-confidence", type=float, default=0.3,
                   help="deep SORT's detection confidence filter")
    p.add_argument("--max-frames", type=int, default=None)
    p.add_argument("--threads", type=int, default=2, help="torch threads for the detector")
    p.add_argument("--precision", choices=("fp32", "bf16"), default="fp32",
                   help="the detector's arithmetic (bf16 needs a CPU with AVX512-BF16 or AMX)")
    p.set_defaults(func=main)


def open_source(source: str) -> cv2.VideoCapture:
    """A video file or, for an all-digit source, a camera index."""
    if source.isdigit():
        cap = cv2.VideoCapture(int(source))
        if not cap.isOpened():
            raise InputError(f"camera {source}: OpenCV cannot open it on this machine")
        return cap
    path = Path(source)
    if not path.is_file():
        raise InputError(f"{path}: no such video file")
    cap = cv2.VideoCapture(str(path))
    ok, _ = cap.read() if cap.isOpened() else (False, None)
    if not ok:
        raise InputError(f"{path}: not a video OpenCV can decode (no frame could be read)")
    cap.set(cv2.CAP_PROP_POS_FRAMES, 0)
    return cap


def build_stack(args: argparse.Namespace):
    from perception.detector import Detector
    from perception.detector.detector import check_precision
    from perception.stack import PerceptionStack
    from perception.tracking import HistogramEncoder, Tracker, TrackerConfig

    weights = Path(args.weights) if args.weights else assets.DETECTOR_WEIGHTS
    if not weights.is_file():
        raise InputError(f"{weights}: no detector weights there (give --weights FILE)")
    precision = check_precision(getattr(args, "precision", "fp32"), "--precision")
    detector = Detector.from_weights(weights, threads=args.threads,
                                     conf_threshold=args.conf_threshold, precision=precision)
    enc_path = Path(args.encoder_weights) if args.encoder_weights else assets.ENCODER_WEIGHTS
    if enc_path.is_file():
        from perception.tracking import AppearanceEncoder

        encoder = AppearanceEncoder.from_weights(enc_path, threads=1)
    elif args.encoder_weights:
        raise InputError(f"{enc_path}: no appearance-encoder weights there")
    else:
        encoder = HistogramEncoder()
    tracker = Tracker(TrackerConfig(min_confidence=args.min_confidence, nn_budget=100))
    return PerceptionStack(detector.detect, encoder, tracker)


def main(args: argparse.Namespace) -> int:
    cap = open_source(args.source)
    stack = build_stack(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fps = cap.get(cv2.CAP_PROP_FPS) or 10.0
    writer = annotate.VideoWriter(out / ".video.partial.mp4", fps)
    det_lines, track_lines, n = [], [], 0
    try:
        while args.max_frames is None or n < args.max_frames:
            ok, bgr = cap.read()
            if not ok:
                break
            n += 1
            rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
            dets, tracks = stack.step(rgb)
            for d in dets:
                det_lines.append(f"{n},-1,{d[0]:.2f},{d[1]:.2f},{d[2] - d[0]:.2f},"
                                 f"{d[3] - d[1]:.2f},{d[4]:.4f},-1,-1,-1")
            for t in tracks:
                x1, y1, x2, y2 = t.box
                track_lines.append(f"{n},{t.track_id},{x1:.2f},{y1:.2f},{x2 - x1:.2f},"
                                   f"{y2 - y1:.2f},1,-1,-1,-1")
            img = rgb.copy()
            annotate.draw_detections(img, dets)
            annotate.draw_tracks(img, tracks)
            writer.write(img)
            if sys.stderr.isatty():
                print(f"\rframe {n}", end="", file=sys.stderr)
    finally:
        cap.release()
        writer.close()
    if n == 0:
        raise InputError(f"{args.source}: no frames could be read")
    (out / ".video.partial.mp4").replace(out / "video.mp4")
    _write(out / "tracks.txt", track_lines)
    _write(out / "det.txt", det_lines)
    report = {"source": args.source, "frames": n, "timing": stack.timing_ms()}
    if args.gt:
        from perception.metrics import score_files

        report.update(score_files(args.gt, out / "tracks.txt", out / "det.txt"))
    _write(out / "report.json", [json.dumps(report, indent=2)])
    print(f"{n} frames → {out}: video.mp4, tracks.txt, det.txt, report.json")
    if "tracking" in report:
        t = report["tracking"]
        print(f"  MOTA {t['MOTA']:.3f}  IDF1 {t['IDF1']:.3f}  HOTA {t['HOTA']:.3f}  "
              f"IDSW {t['IDSW']}")
    return 0


def _write(path: Path, lines: list[str]) -> None:
    write_text_atomic(path, "\n".join(lines) + ("\n" if lines else ""))


__all__ = ["main", "register"]
