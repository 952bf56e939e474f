"""Sub-commands of :mod:`perception.detector`: ``train``, ``anchors`` and ``export onnx``.

(``perception bench detector`` is dispatched by perception/cli.py to bench.main.)
"""

from __future__ import annotations

import argparse
import json
import sys

from perception.detector.configs import CONFIGS, DEFAULT_CONFIG


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this package's sub-commands to ``perception``."""
    tr = subparsers.add_parser("train", help="train a detector with the paper's recipe")
    tr.add_argument("--data", required=True, action="append",
                    help="dataset folder (dataset.yaml, images/, labels/ or voc/); repeat to "
                         "train on several as one")
    tr.add_argument("--config", default=DEFAULT_CONFIG, choices=sorted(CONFIGS))
    tr.add_argument("--out", required=True, help="output folder (best.pt, last.pt, history.csv, loss.png)")
    tr.add_argument("--epochs", type=int, default=50, help="maximum epochs (early stopping ends sooner)")
    tr.add_argument("--batch-size", type=int, default=2, help="images per step (the paper: 2)")
    tr.add_argument("--img-size", default=None,
                    help="input side in px or WIDTHxHEIGHT (512x384: a 4:3 frame without "
                         "padding), multiples of 32 (default 416)")
    tr.add_argument("--lr", type=float, default=1e-3, help="Adam learning rate at the start")
    tr.add_argument("--workers", type=int, default=0, help="data-loading worker processes")
    tr.add_argument("--max-images", type=int, default=None, help="use only this many images")
    tr.add_argument("--steps-per-epoch", "--max-batches", dest="max_batches", type=int,
                    default=None, help="batches per epoch, drawn afresh from the shuffled "
                    "pool each epoch (default: one pass over it; it also caps validation batches); "
                    "--max-batches is its old name")
    tr.add_argument("--init", default=None, help="weights file to start from (transfer learning)")
    tr.add_argument("--init-parts", choices=("all", "backbone"), default="all",
                    help="what --init copies: all matching tensors, or the backbone only "
                         "(the head starts fresh: two heads compared from one backbone)")
    tr.add_argument("--anchors", choices=("kmeans", "config", "init", "init-scaled"),
                    default=None,
                    help="k-means over the training labels, the config's defaults, those of "
                         "the --init weights in pixels (the default with --init: "
                         "fine-tuning), or those rescaled by the width ratio (init-scaled: "
                         "kept to remake the files trained that way)")
    tr.add_argument("--threads", type=int, default=2, help="torch threads")
    tr.add_argument("--precision", choices=("fp32", "bf16"), default="fp32",
                    help="bf16: bfloat16 autocast (needs a CPU with AVX512-BF16 or AMX)")
    tr.add_argument("--split-block", type=int, default=1,
                    help="split train/validation in runs of N consecutive images (e.g. one "
                         "episode or clip) so near-duplicate frames stay on one side")
    tr.add_argument("--recipe", choices=("paper", "sim"), default="paper",
                    help="paper: Eq. 1-4 and the paper's recipe, unchanged; sim: the shipped "
                         "weights' recipe (see perception/detector/recipe.py)")
    tr.add_argument("--val-images", type=int, default=None,
                    help="validate on about this many images (whole --split-block runs) "
                         "instead of the dataset's split fraction")
    ab = tr.add_argument_group("sim recipe switches (ablations)")
    ab.add_argument("--assign", choices=("multi", "single"), default=None,
                    help="positives: every fitting anchor at up to 3 cells (sim), or one")
    ab.add_argument("--box-loss", choices=("ciou", "giou"), default=None)
    ab.add_argument("--obj-target", choices=("iou", "one"), default=None)
    ab.add_argument("--obj-pos-weight", type=float, default=None, metavar="W",
                    help="objectness loss weight at positives, negatives 1 (sim: 1)")
    ab.add_argument("--box-weight", type=float, default=None, metavar="W",
                    help="weight of the box (1 - CIoU) term against objectness 1 (sim: 0.05)")
    ab.add_argument("--multi-scale", nargs="?", const="0.75,1,1.25", default=None,
                    metavar="S1,S2,...",
                    help="train each batch at one of these input scales (sizes rounded to "
                         "32 px; default 0.75,1,1.25 of --img-size); validation at 1")
    ab.add_argument("--no-ema", dest="ema", action="store_false", default=None)
    ab.add_argument("--schedule", choices=("cosine", "plateau"), default=None)
    ab.add_argument("--no-mosaic", dest="mosaic", action="store_false", default=None)
    ab.add_argument("--no-affine", dest="affine", action="store_false", default=None)
    ab.add_argument("--no-hsv", dest="hsv", action="store_false", default=None)
    tr.add_argument("--no-resume", action="store_true", help="ignore OUT/last.pt and start over")
    tr.add_argument("--quiet", action="store_true", help="no progress output")
    tr.set_defaults(func=_train)

    an = subparsers.add_parser("anchors", help="k-means (1 - IoU) anchors of a dataset")
    an.add_argument("dataset", help="dataset folder")
    an.add_argument("--k", type=int, default=6, help="number of anchors (6: improved, 9: standard)")
    an.add_argument("--img-size", type=int, default=416, help="letterboxed input side in px")
    an.add_argument("--seed", type=int, default=0)
    an.set_defaults(func=_anchors)

    ex = subparsers.add_parser("export", help="export a detector")
    ex_sub = ex.add_subparsers(dest="format", required=True)
    onnx = ex_sub.add_parser("onnx", help="ONNX (needs onnx; onnxruntime to run it)")
    onnx.add_argument("--weights", required=True)
    onnx.add_argument("--out", required=True)
    onnx.add_argument("--img-size", default=None,
                      help="input side in px or WIDTHxHEIGHT (default: the weights' own)")
    onnx.add_argument("--opset", type=int, default=17)
    onnx.add_argument("--int8", action="store_true",
                      help="static int8 quantization of the network, calibrated on --calibrate "
                           "images (detector.precision int8 reads NAME-int8.onnx beside NAME.pt)")
    onnx.add_argument("--calibrate", action="append", default=None, metavar="DATA",
                      help="dataset folder of calibration images (with --int8; repeat to pool)")
    onnx.add_argument("--calibration-images", type=int, default=64, metavar="N",
                      help="the first N images of --calibrate (default 64)")
    onnx.set_defaults(func=_export_onnx)


def _scales(text: str | None) -> tuple[float, ...] | None:
    """``--multi-scale``'s comma list as floats (None when not given)."""
    from perception.errors import InputError

    if text is None:
        return None
    try:
        return tuple(float(t) for t in text.split(","))
    except ValueError:
        raise InputError(f"--multi-scale {text!r}: expected scales like 0.75,1,1.25") from None


def _train(args: argparse.Namespace) -> int:
    from perception.detector.recipe import make_recipe
    from perception.detector.train import train

    recipe = make_recipe(args.recipe, assign=args.assign, box_loss=args.box_loss,
                         obj_target=args.obj_target, obj_pos_weight=args.obj_pos_weight,
                         box_weight=args.box_weight,
                         multi_scale=_scales(args.multi_scale),
                         ema=args.ema, schedule=args.schedule,
                         mosaic=args.mosaic, affine=args.affine, hsv=args.hsv)
    summary = train(
        args.data, args.config, args.out, epochs=args.epochs, batch_size=args.batch_size,
        img_size=args.img_size, lr=args.lr, workers=args.workers, max_images=args.max_images,
        max_batches=args.max_batches, init=args.init,
        init_parts=args.init_parts, anchors=args.anchors, threads=args.threads,
        precision=args.precision, split_block=args.split_block, recipe=recipe,
        val_images=args.val_images, resume=not args.no_resume, quiet=args.quiet,
    )
    print(json.dumps(summary, indent=2))
    return 0


def _anchors(args: argparse.Namespace) -> int:
    from perception.detector.anchors import kmeans_anchors, split_by_scale
    from perception.detector.datasets import letterboxed_sizes, read_dataset
    from perception.errors import InputError

    spec = read_dataset(args.dataset)
    wh = letterboxed_sizes(list(spec.samples), spec.names, args.img_size)
    if args.k < 1 or len(wh) < args.k:
        raise InputError(f"{args.dataset}: --k {args.k} needs at least that many labelled boxes; found {len(wh)}.")
    centres, mean_iou = kmeans_anchors(wh, k=args.k, seed=args.seed)
    print(f"{len(wh)} boxes, letterboxed to {args.img_size} px; k = {args.k}; mean best IoU {mean_iou:.4f}")
    if args.k % 3 == 0:
        for s, group in enumerate(split_by_scale(centres, args.k // 3)):
            grid = args.img_size // (32 >> s)
            print(f"scale {grid}x{grid}: " + "  ".join(f"{w:.0f}x{h:.0f}" for w, h in group))
    else:
        print("anchors: " + "  ".join(f"{w:.0f}x{h:.0f}" for w, h in centres))
    sys.stdout.flush()
    return 0


def _export_onnx(args: argparse.Namespace) -> int:
    from perception.errors import InputError

    if args.int8:
        from perception.detector.quantize import quantize_int8

        if not args.calibrate:
            raise InputError("perception export onnx --int8: give --calibrate DATA, a dataset "
                             "folder of images from the detector's domain")
        out = quantize_int8(args.weights, args.out, args.calibrate, args.calibration_images,
                            args.img_size)
        print(out)
        return 0
    if args.calibrate:
        raise InputError("perception export onnx: --calibrate is for --int8 only")
    from perception.detector.export import export_onnx

    out = export_onnx(args.weights, args.out, args.img_size, args.opset)
    print(out)
    return 0
