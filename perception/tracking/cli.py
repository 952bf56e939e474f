"""Sub-commands ``perception track`` and ``perception train-encoder``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from perception.errors import InputError
from perception.settings.groups import TRACKER


def _budget(text: str) -> int | None:
    if text.lower() in ("none", "null", "0"):
        return None
    return int(text)


# (TrackerConfig field, flag type, help): one flag each; defaults from the settings schema
# (the closed loop's), or from --preset
_TRACK_FLAGS = (
    ("min_confidence", float, None),
    ("max_cosine_distance", float, None),
    ("nn_budget", _budget, "gallery size per track; 'none' = unbounded (the reference "
     "preset's)"),
    ("max_age", int, "misses before deletion (the paper's A_max)"),
    ("n_init", int, None),
    ("max_iou_distance", float, None),
    ("nms_max_overlap", float, None),
    ("min_detection_height", float, None),
    ("lambda_motion", float, "Eq. 7 weight of the Mahalanobis distance (0 = reference)"),
)


def _help(name: str, text: str | None) -> str:
    s = TRACKER.settings[name]
    default = 0.0 if name == "lambda_motion" else s.default
    return f"{text or s.doc} (default {default}; {s.range_text()})"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this package's sub-commands to ``perception``."""
    p = subparsers.add_parser(
        "track",
        help="deep SORT on a MOTChallenge detection file",
        description="deep SORT on a detection file: comma text or .npy, rows "
        "frame,id,x,y,w,h,conf,x,y,z[,features...]. Writes frame,id,x,y,w,h,1,-1,-1,-1 (two "
        "decimals). Defaults: the settings schema's tracker group, as the closed loop "
        "(`paddysim settings tracker`); --preset reference gives deep_sort_app.py's.",
    )
    p.add_argument("--dets", required=True, help="detection file (.txt/.csv or .npy)")
    p.add_argument("--out", required=True, help="hypotheses file to write")
    for name, kind, help_text in _TRACK_FLAGS:
        p.add_argument("--" + name.replace("_", "-"), type=kind, default=argparse.SUPPRESS,
                       help=_help(name, help_text))
    p.add_argument("--preset", default=None, metavar="|".join(TRACKER.presets),
                   help="start from a named set of tracker values: reference = "
                        "deep_sort_app.py's (min_confidence 0.8, nn_budget none)")
    p.add_argument("--tracker", default="deepsort",
                   help="variant: deepsort (default, the reference), sort, bytetrack, strongsort")
    p.add_argument("--ego-motion", default=None, metavar="FILE",
                   help="per-frame 3x3 image transforms 'frame,h11,...,h33' (ego-motion "
                        "compensation)")
    p.set_defaults(func=_track)

    t = subparsers.add_parser(
        "train-encoder",
        help="train the appearance encoder on identity crops",
        description="Train the appearance CNN on crops in DIR/<identity>/*.png; writes "
        "encoder.pt and metrics.json (loss, rank-1 on held-out identities) to --out.",
    )
    t.add_argument("--crops", required=True, help="folder with one sub-folder per identity")
    t.add_argument("--out", required=True, help="output folder")
    t.add_argument("--epochs", type=int, default=20)
    t.add_argument("--batch-size", type=int, default=64)
    t.add_argument("--lr", type=float, default=1e-3)
    t.add_argument("--loss", choices=["cosine-softmax", "triplet", "both", "distill"],
                   default="cosine-softmax", help="both = cosine softmax + batch-hard "
                   "triplet; distill = only the --teacher term")
    t.add_argument("--sampler", choices=["random", "groups"], default="random",
                   help="groups: P x K batches of whole scenes, so that look-alikes of one "
                        "scene are each other's negatives (hard-negative mining)")
    t.add_argument("--crops-per-identity", type=int, default=4, help="K of --sampler groups")
    t.add_argument("--init", default=None, metavar="FILE", help="start from this encoder.pt")
    t.add_argument("--teacher", default=None, metavar="FILE",
                   help="an encoder.pt whose descriptors the new network also learns "
                   "(1 - cosine on the same crops, added to --loss)")
    t.add_argument("--distill-weight", type=float, default=1.0,
                   help="weight of the --teacher term (1)")
    t.add_argument("--widths", default=None, metavar="A,B,C",
                   help="stage widths of a new network (default 32,64,128)")
    t.add_argument("--stem-stride", type=int, default=1, choices=[1, 2],
                   help="stride of a new network's stem (2: a quarter of the work)")
    t.add_argument("--held-out", type=float, default=0.2, help="fraction of identities held out")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--threads", type=int, default=None, help="torch threads")
    t.add_argument("--quiet", action="store_true")
    t.set_defaults(func=_train_encoder)


def _tracker_values(args: argparse.Namespace) -> dict:
    """The tracker values of the flags: the schema's defaults, then ``--preset``, then the
    flags given; each checked against the schema, naming its flag."""
    values = {name: TRACKER.settings[name].default for name, _, _ in _TRACK_FLAGS}
    values["lambda_motion"] = 0.0
    if args.preset:
        values.update(TRACKER.preset(args.preset))
    kind = args.tracker if args.tracker in TRACKER.kinds else None
    for name, _, _ in _TRACK_FLAGS:
        if name in vars(args):
            flag = "--" + name.replace("_", "-")
            values[name] = TRACKER.setting_for(name, kind).validate(
                getattr(args, name), flag, "perception track")
    return values


def _track(args: argparse.Namespace) -> int:
    from perception.tracking.config import TrackerConfig
    from perception.tracking.mot_app import track_file
    from perception.tracking.registry import BUILTIN_TRACKERS

    if args.tracker not in BUILTIN_TRACKERS:
        raise InputError(f"--tracker {args.tracker!r}: expected one of "
                         f"{', '.join(BUILTIN_TRACKERS)}.")
    values = _tracker_values(args)
    tracker = None
    if args.tracker == "deepsort":
        config = TrackerConfig(**values)
    else:
        from perception.tracking.registry import build_variant

        config = None
        params = {k: v for k, v in values.items() if k != "lambda_motion"}
        if "lambda_motion" in vars(args):
            params["lambda_motion"] = args.lambda_motion
        tracker = build_variant(args.tracker, params)
    transforms = None
    if args.ego_motion:
        from perception.tracking.ego_motion import read_transforms

        transforms = read_transforms(args.ego_motion)
    track_file(args.dets, args.out, config, tracker, transforms)
    return 0


def _train_encoder(args: argparse.Namespace) -> int:
    from perception.appearance.encoder_train import TrainConfig, train_to_folder

    names = ("epochs", "batch_size", "lr", "loss", "held_out", "seed", "threads", "sampler",
             "crops_per_identity", "init", "teacher", "distill_weight", "stem_stride")
    if args.teacher is not None and not Path(args.teacher).is_file():
        raise InputError(f"--teacher {args.teacher}: no such encoder weights file.")
    widths = None
    if args.widths is not None:
        try:
            widths = tuple(int(w) for w in args.widths.split(","))
        except ValueError:
            widths = ()
        if len(widths) < 2 or min(widths) < 1:
            raise InputError(f"--widths {args.widths!r}: expected two or more positive "
                             "integers such as 16,32,64.")
    if args.init is not None and (widths is not None or args.stem_stride != 1):
        raise InputError("--widths and --stem-stride shape a new network; --init continues "
                         "the one in its file: give one or the other.")
    if args.crops_per_identity < 2:
        raise InputError(f"--crops-per-identity must be 2 or more, got {args.crops_per_identity}.")
    if args.init is not None and not Path(args.init).is_file():
        raise InputError(f"--init {args.init}: no such encoder weights file.")
    config = TrainConfig(**{name: getattr(args, name) for name in names}, widths=widths)
    metrics = train_to_folder(args.crops, args.out, config, quiet=args.quiet)
    if not args.quiet:
        print(
            json.dumps(
                {
                    "rank1_held_out": metrics["rank1_held_out"],
                    "reid_held_out": metrics.get("reid_held_out"),
                    "final_loss": metrics["loss_per_epoch"][-1],
                }
            )
        )
    return 0
