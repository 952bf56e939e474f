"""`paddysim score`: score any MOTChallenge ground truth against tracks (and detections).

Prints a table (overall and per class) and, with ``--json OUT``, writes the same numbers as
``report.json`` does: ``{"tracking": {...}, "detection": {...}}`` (``detection`` only with
``--dets``), written to a temporary file first and then renamed, so a failed run never
leaves half a file. Bad input raises :class:`perception.errors.InputError` (exit 2). Files
that share no frame score (every GT box missed, every track a false positive, as TrackEval
scores them) with a note on stderr naming both files.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from perception.clitools import add_scoring_arguments
from perception.errors import InputError
from perception.fileio import write_text_atomic

_TRACK_ROWS = ("MOTA", "MOTP", "IDF1", "HOTA", "DetA", "AssA", "IDSW", "Frag", "FP", "FN",
               "MT", "ML")
_DET_ROWS = ("mIoU", "mIoU_matched", "precision", "recall", "AP50")
_FILES = (("--gt", "gt.txt: frame,id,x,y,w,h,active,class,visibility"),
          ("--tracks", "tracks: frame,id,x,y,w,h,conf,class,..."),
          ("--dets", "detections: frame,-1,x,y,w,h,conf,class,... (optional)"))


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``paddysim score`` to the ``paddysim`` command line."""
    p = subparsers.add_parser(
        "score",
        help="score MOTChallenge files (MOTA, IDF1, HOTA, mIoU, AP50)",
        description="Score a MOTChallenge ground-truth file against tracks (and detections). "
                    "GT below --min-visibility or --min-height, or with active=0, is don't-care.",
    )
    for flag, layout in _FILES:
        p.add_argument(flag, required=flag != "--dets", help=layout)
    add_scoring_arguments(p)
    p.add_argument("--json", dest="json_out", metavar="OUT", help="write the scores as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Score, print the table, write JSON if asked; 0 on success."""
    from perception.metrics import score_arrays
    from perception.metrics.score import frames_apart
    from perception.mot_io import read_dets, read_gt, read_tracks

    if args.json_out and not Path(args.json_out).resolve().parent.is_dir():
        raise InputError(f"--json {args.json_out}: its folder does not exist.")
    gt, tracks = read_gt(args.gt), read_tracks(args.tracks)
    dets = None if args.dets is None else read_dets(args.dets)
    for hyp in (tracks, dets):
        note = None if hyp is None else frames_apart(gt, hyp)
        if note:
            print(f"paddysim score: note: {note}", file=sys.stderr)
    result = score_arrays(gt, tracks, dets, args.min_visibility, args.min_height)
    print(format_table(result))
    if args.json_out:
        payload = dict(result)
        payload["inputs"] = {"gt": str(args.gt), "tracks": str(args.tracks), "dets": args.dets,
                             "min_visibility": args.min_visibility,
                             "min_height": args.min_height}
        write_json_atomic(Path(args.json_out), payload)
        print(f"wrote {args.json_out}")
    return 0


def _cell(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.4f}"
    return str(value)


def _table(title: str, rows: tuple[str, ...], columns: dict[str, dict]) -> list[str]:
    names = list(columns)
    width = max(14, *(len(n) + 2 for n in names))
    lines = [f"{title:<14}" + "".join(f"{n:>{width}}" for n in names)]
    for key in rows:
        lines.append(f"{key:<14}" + "".join(f"{_cell(columns[n].get(key, '-')):>{width}}"
                                             for n in names))
    return lines


def format_table(result: dict) -> str:
    """A plain-text table of the tracking (and detection) scores, overall and per class."""
    trk = result["tracking"]
    lines = _table("tracking", _TRACK_ROWS, {"overall": trk, **trk["per_class"]})
    lines.append(f"(per-class tracks by {trk['per_class_source']}; "
                 f"{trk['num_gt_dets']} GT boxes, {trk['num_tracker_dets']} track boxes, "
                 f"{trk['num_frames']} frames)")
    det = result.get("detection")
    if det is not None:
        lines.append("")
        lines += _table("detection", _DET_ROWS + ("n_gt", "n_det"),
                        {"overall": det, **det["per_class"]})
        if det.get("per_distance"):
            lines.append("")
            lines += _table("distance", ("mIoU", "mIoU_matched", "recall", "n_gt"),
                            det["per_distance"])
    return "\n".join(lines)


def write_json_atomic(path: Path, payload: dict) -> None:
    """Write ``payload`` as JSON to ``path`` (temporary file, then rename); the folder must
    exist — a typo in ``--json`` is an input error, not a new folder."""
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"--json {path}: folder {folder} does not exist.")
    write_text_atomic(path, json.dumps(payload, indent=2, allow_nan=False) + "\n")
