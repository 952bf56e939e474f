"""Sub-commands ``perception track`` and ``perception train-encoder``."""

from __future__ import annotations

import argparse
import json

from perception.tracking.config import TrackerConfig

_D = TrackerConfig()


def _budget(text: str) -> int | None:
    if text.lower() in ("none", "0"):
        return None
    return int(text)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this package's sub-commands to ``perception``."""
    p = subparsers.add_parser(
        "track",
        help="deep SORT on a MOTChallenge detection file",
        description="deep SORT (reference defaults, deep_sort_app.py) on a detection file: "
        "comma text or .npy, rows frame,id,x,y,w,h,conf,x,y,z[,features...]. Writes "
        "frame,id,x,y,w,h,1,-1,-1,-1 (two decimals).",
    )
    p.add_argument("--dets", required=True, help="detection file (.txt/.csv or .npy)")
    p.add_argument("--out", required=True, help="hypotheses file to write")
    p.add_argument("--min-confidence", type=float, default=_D.min_confidence)
    p.add_argument("--max-cosine-distance", type=float, default=_D.max_cosine_distance)
    p.add_argument(
        "--nn-budget",
        type=_budget,
        default=_D.nn_budget,
        help="gallery size per track; 'none' (default, as deep_sort_app.py) = unbounded",
    )
    p.add_argument(
        "--max-age",
        type=int,
        default=_D.max_age,
        help="misses before deletion (default 30, the paper's A_max)",
    )
    p.add_argument("--n-init", type=int, default=_D.n_init)
    p.add_argument("--max-iou-distance", type=float, default=_D.max_iou_distance)
    p.add_argument("--nms-max-overlap", type=float, default=_D.nms_max_overlap)
    p.add_argument("--min-detection-height", type=float, default=_D.min_detection_height)
    p.add_argument(
        "--lambda-motion",
        type=float,
        default=_D.lambda_motion,
        help="Eq. 7 weight of the Mahalanobis distance (0 = reference)",
    )
    p.add_argument(
        "--tracker",
        default="deepsort",
        help="variant: deepsort (default, the reference), sort, bytetrack, strongsort",
    )
    p.add_argument(
        "--ego-motion",
        default=None,
        metavar="FILE",
        help="per-frame 3x3 image transforms 'frame,h11,...,h33' (ego-motion compensation)",
    )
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
    t.add_argument("--loss", choices=["cosine-softmax", "triplet"], default="cosine-softmax")
    t.add_argument("--held-out", type=float, default=0.2, help="fraction of identities held out")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--threads", type=int, default=None, help="torch threads")
    t.add_argument("--quiet", action="store_true")
    t.set_defaults(func=_train_encoder)


def _track(args: argparse.Namespace) -> int:
    from perception.errors import InputError
    from perception.tracking.mot_app import track_file

    try:
        config = TrackerConfig(
            min_confidence=args.min_confidence,
            nms_max_overlap=args.nms_max_overlap,
            min_detection_height=args.min_detection_height,
            max_cosine_distance=args.max_cosine_distance,
            nn_budget=args.nn_budget,
            max_age=args.max_age,
            n_init=args.n_init,
            max_iou_distance=args.max_iou_distance,
            lambda_motion=args.lambda_motion,
        )
    except ValueError as err:
        raise InputError(f"bad tracker option: {err}.") from None
    tracker = None
    if args.tracker != "deepsort":
        from dataclasses import asdict

        from perception.tracking.registry import BUILTIN_TRACKERS, build_tracker

        if args.tracker not in BUILTIN_TRACKERS or args.tracker == "none":
            raise InputError(
                f"--tracker {args.tracker!r}: expected one of deepsort, sort, bytetrack, "
                "strongsort."
            )
        params = {k: v for k, v in asdict(config).items() if k not in ("camera", "lambda_motion")}
        if args.lambda_motion != _D.lambda_motion:
            params["lambda_motion"] = args.lambda_motion
        try:
            tracker = build_tracker(args.tracker, params)
        except ValueError as err:
            raise InputError(f"bad tracker option: {err}.") from None
    transforms = None
    if args.ego_motion:
        from perception.tracking.ego_motion import read_transforms

        transforms = read_transforms(args.ego_motion)
    track_file(args.dets, args.out, config, tracker, transforms)
    return 0


def _train_encoder(args: argparse.Namespace) -> int:
    from perception.tracking.encoder_train import TrainConfig, train_to_folder

    config = TrainConfig(
        epochs=args.epochs,
        batch_size=args.batch_size,
        lr=args.lr,
        loss=args.loss,
        held_out=args.held_out,
        seed=args.seed,
        threads=args.threads,
    )
    metrics = train_to_folder(args.crops, args.out, config, quiet=args.quiet)
    if not args.quiet:
        print(
            json.dumps(
                {
                    "rank1_held_out": metrics["rank1_held_out"],
                    "final_loss": metrics["loss_per_epoch"][-1],
                }
            )
        )
    return 0
