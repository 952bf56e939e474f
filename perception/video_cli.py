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
from typing import TYPE_CHECKING

from perception.clitools import fraction, positive
from perception.errors import InputError
from perception.fileio import check_out_dir, staged_dir

if TYPE_CHECKING:
    import cv2


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("track-video", help="detect and track on a video or a camera")
    p.add_argument("source", help="a video file, or a camera index such as 0")
    p.add_argument("--detector", default="yolo", metavar="KIND",
                   help="yolo (--weights), onnx:FILE.onnx or python:MODULE_OR_FILE.py:FACTORY")
    p.add_argument("--weights", default=None, help="detector weights (default: shipped)")
    p.add_argument("--tracker", default="deepsort", metavar="KIND",
                   help="deepsort, none or python:MODULE_OR_FILE.py:FACTORY")
    p.add_argument("--encoder", default="auto", metavar="KIND",
                   help="auto, cnn, histogram, constant or python:MODULE_OR_FILE.py:FACTORY")
    p.add_argument("--encoder-weights", default=None,
                   help="appearance encoder (default: shipped; colour histogram if absent)")
    p.add_argument("--out", default="track-video-out",
                   help="output folder (refused when it exists and is not empty)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace a non-empty --out whole, once the run is complete")
    p.add_argument("--gt", default=None, help="MOTChallenge gt.txt to score against")
    p.add_argument("--conf-threshold", type=fraction, default=0.3)
    p.add_argument("--min-confidence", type=fraction, default=0.3,
                   help="deep SORT's detection confidence filter")
    p.add_argument("--max-frames", type=positive(int), default=None)
    p.add_argument("--threads", type=positive(int), default=2, help="torch threads for the detector")
    p.add_argument("--precision", choices=("fp32", "bf16"), default="fp32",
                   help="the detector's arithmetic (bf16 needs a CPU with AVX512-BF16 or AMX)")
    p.set_defaults(func=main)


def open_source(source: str) -> cv2.VideoCapture:
    """A video file or, for an all-digit source, a camera index."""
    import cv2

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


def stack_config(args: argparse.Namespace) -> dict:
    """The perception settings (:func:`perception.build.default_config`) from the flags,
    checked against the settings schema (a flag's value out of range is an InputError
    naming the flag's setting)."""
    from perception.build import default_config, merge_config

    config = default_config()
    config["detector"].update(kind=args.detector, weights=args.weights,
                              conf_threshold=args.conf_threshold, threads=args.threads,
                              precision=getattr(args, "precision", "fp32"))
    encoder = args.encoder
    if encoder == "auto" and args.encoder_weights:
        encoder = "cnn"  # named weights must exist: no silent fallback to the histogram
    config["encoder"].update(kind=encoder, weights=args.encoder_weights)
    config["tracker"].update(kind=args.tracker, min_confidence=args.min_confidence)
    return merge_config(config, where="perception track-video")


def build_stack(args: argparse.Namespace):
    """The stack of ``perception.build`` for the flags."""
    from perception.build import build_stack as build

    return build(stack_config(args))


def main(args: argparse.Namespace) -> int:
    out = check_out_dir(args.out, args.overwrite)  # refused before any work starts
    cap = open_source(args.source)
    stack = build_stack(args)
    with staged_dir(out, args.overwrite) as stage:
        n = _track(args, cap, stack, stage)
    print(f"{n} frames → {out}: video.mp4, tracks.txt, det.txt, report.json")
    report = json.loads((out / "report.json").read_text())
    if "tracking" in report:
        t = report["tracking"]
        print(f"  MOTA {t['MOTA']:.3f}  IDF1 {t['IDF1']:.3f}  HOTA {t['HOTA']:.3f}  "
              f"IDSW {t['IDSW']}")
    return 0


def _track(args: argparse.Namespace, cap: cv2.VideoCapture, stack, stage: Path) -> int:
    """Every frame of ``cap`` through ``stack``; the folder's files written into ``stage``
    (moved into place by the caller only when this returns). Returns the frame count."""
    import cv2

    from perception import annotate
    from perception.mot_io import detection_lines
    from perception.mot_io import track_lines as track_lines_of

    fps = cap.get(cv2.CAP_PROP_FPS) or 10.0
    det_lines, track_lines, n = [], [], 0
    writer = annotate.VideoWriter(stage / "video.mp4", fps)
    try:
        while args.max_frames is None or n < args.max_frames:
            ok, bgr = cap.read()
            if not ok:
                break
            n += 1
            rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
            dets, features, tracks = stack.step(rgb)
            det_lines += detection_lines(n, dets, features)
            track_lines += track_lines_of(n, tracks)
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
    _write(stage / "tracks.txt", track_lines)
    _write(stage / "det.txt", det_lines)
    report = {"source": args.source, "frames": n, "timing": stack.timing_ms()}
    if args.gt:
        from perception.metrics import score_files

        report.update(score_files(args.gt, stage / "tracks.txt", stage / "det.txt"))
    _write(stage / "report.json", [json.dumps(report, indent=2)])
    return n


def _write(path: Path, lines: list[str]) -> None:
    """``lines`` into ``path`` inside the staging folder (moved into place whole)."""
    path.write_text("\n".join(lines) + ("\n" if lines else ""), encoding="utf-8")


__all__ = ["main", "register"]
