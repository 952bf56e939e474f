"""The paper's training recipe: flips, seeded 65/35 split, Adam 1e-3, LR halved after 2
epochs without validation improvement, early stop after 3, best weights kept.

Writes into ``out_dir``: ``best.pt`` (weights of the best validation epoch, loadable by
:meth:`Detector.from_weights`), ``last.pt`` (checkpoint to resume from; also loadable as weights), ``history.csv``,
``loss.png`` and ``summary.json``. Running the same command again after a kill resumes from
the last completed epoch (``resume=False`` starts over).
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import torch
from torch.utils.data import DataLoader
from tqdm import tqdm

from perception.detector.anchors import kmeans_anchors, split_by_scale
from perception.detector.configs import get_config
from perception.detector.datasets import letterboxed_sizes, read_datasets, split_samples
from perception.detector.detector import check_precision
from perception.detector.ema import ModelEMA
from perception.detector.history import plot_losses, write_csv
from perception.detector.input_size import parse_input_size, size_text
from perception.detector.loss import yolo_loss
from perception.detector.loss_sim import sim_loss
from perception.detector.model import YOLOv3, build_model
from perception.detector.multiscale import MultiScale
from perception.detector.recipe import Recipe, make_recipe
from perception.detector.schedule import cosine_lr
from perception.detector.train_data import DetectionDataset, collate
from perception.detector.weights import (
    CHECKPOINT_FORMAT,
    atomic_torch_save,
    load_weights,
    save_weights,
    weights_dict,
)
from perception.detector.widen import is_wider, widen_into
from perception.errors import InputError
from perception.fileio import write_text_atomic


def _choose_anchors(model_cfg, train_samples, names, size: int, mode: str | None, seed: int,
                    source: YOLOv3 | None = None, source_path: str | None = None) -> torch.Tensor:
    """``(S, 3, 2)`` anchors px at ``size``: k-means over the training labels, the config's,
    or those of ``source`` (the ``--init`` model, kept in pixels at any input size: its box
    offsets were learned against them; the default when it has as many scales).
    ``init-scaled`` rescales the source's by the width ratio (the 4:3 stage of ``make
    models`` was trained with it)."""
    k = 3 * model_cfg.num_scales
    fits = source is not None and source.anchors.shape[0] == model_cfg.num_scales
    scaled = mode == "init-scaled"
    mode = "init" if scaled else mode
    if mode == "init" and source is None:
        raise InputError("--anchors init: needs --init, the weights file to take them from.")
    if mode == "init" and not fits:
        raise InputError(f"{source_path}: its anchors cover {source.anchors.shape[0]} scales; "
                         f"config {model_cfg.name!r} predicts at {model_cfg.num_scales}.")
    if mode == "init" or (mode is None and fits):
        ratio = size / source.input_size if scaled else 1.0
        return (source.anchors * ratio).detach().clone()
    config_anchors = torch.tensor(model_cfg.anchors, dtype=torch.float32) * (size / model_cfg.input_size)
    if mode == "config":
        return config_anchors
    wh = letterboxed_sizes(train_samples, names, size)
    if len(wh) < k:
        return config_anchors
    centres, _ = kmeans_anchors(wh, k=k, seed=seed)
    return torch.from_numpy(split_by_scale(centres, model_cfg.num_scales))


INIT_PARTS = ("all", "backbone")


def _transfer(model: YOLOv3, source: YOLOv3, parts: str = "all") -> int:
    """Copy every tensor of ``source`` whose name and shape match; returns how many.

    ``parts="backbone"`` copies the backbone's only and leaves the head at its fresh
    initialisation (two heads compared from one trained backbone: Table 3). With ``all``,
    a wider model of the same layout (``yolov3-paddy-lite-wide`` from a lite file) instead
    starts computing the source's function (widen.py) and counts the modules it filled.
    """
    if parts == "all" and is_wider(model, source):
        return widen_into(model, source)
    own = model.state_dict()
    # anchors are not weights: --anchors chooses them (the init's, in pixels, by default)
    matched = {k: v for k, v in source.state_dict().items()
               if k in own and own[k].shape == v.shape and k != "anchors"
               and (parts == "all" or k.startswith("backbone."))}
    model.load_state_dict(matched, strict=False)
    return len(matched)


def _batch_loss(model: YOLOv3, maps, targets, recipe: Recipe):
    anchors = model.anchors
    if recipe.loss == "sim":
        return sim_loss(maps, targets, anchors, model.strides, model.num_classes,
                        model.config.xy_scale, recipe.sim_loss)
    return yolo_loss(maps, targets, anchors, model.strides, model.num_classes)


def _run_epoch(model, loader, optimizer, max_batches, desc: str, quiet: bool,
               bf16: bool = False, recipe: Recipe | None = None, before_step=None,
               after_step=None, rescale=None) -> dict[str, float]:
    """One pass; trains when ``optimizer`` is given. Returns batch-averaged loss parts.

    ``bf16``: the network's forward (and so its backward) under bfloat16 autocast; the maps
    are cast back to float32 for the loss, and the weights and Adam's state stay float32.
    ``before_step()`` runs before each optimiser step (the learning rate) and
    ``after_step()`` after it (the weight average), when given. ``rescale(images,
    targets)`` resizes each training batch (multi-scale training), when given.
    """
    recipe = recipe or make_recipe("paper")
    training = optimizer is not None
    model.train(training)
    totals: dict[str, float] = {}
    n = 0
    total = len(loader) if max_batches is None else min(len(loader), max_batches)
    bar = tqdm(total=total, desc=desc, leave=False, disable=quiet or not sys.stderr.isatty())
    with torch.set_grad_enabled(training):
        for images, targets in loader:
            if n >= total:
                break
            if training and rescale is not None:
                images, targets = rescale(images, targets)
            with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
                maps = model(images)
            maps = [m.float() for m in maps]
            loss, parts = _batch_loss(model, maps, targets, recipe)
            if training:
                if before_step is not None:
                    before_step()
                optimizer.zero_grad(set_to_none=True)
                loss.backward()
                torch.nn.utils.clip_grad_norm_(model.parameters(), 10.0)
                optimizer.step()
                if after_step is not None:
                    after_step()
            for k, v in parts.items():
                totals[k] = totals.get(k, 0.0) + v
            n += 1
            bar.update(1)
            bar.set_postfix(loss=f"{totals['loss'] / n:.3f}")
    bar.close()
    return {k: v / max(n, 1) for k, v in totals.items()}


def _val_metrics(model: YOLOv3, samples, names, size: tuple[int, int], precision: str
                 ) -> dict[str, float]:
    """Strict / matched mIoU and AP50 of ``model`` on the validation images (original
    pixels, conf ≥ 0.05 so that AP sees the curve)."""
    from perception.detector.detector import Detector
    from perception.detector.evaluate import collect_samples, score

    det = Detector(model, class_names=names, input_size=size[0], input_height=size[1],
                   conf_threshold=0.05,
                   precision="bf16" if precision == "bf16" else "fp32")
    arrays, _ = collect_samples(det, samples, names)
    res = score(arrays, tuple(names))
    return {"AP50": res["AP50"], "mIoU": res["mIoU"], "mIoU_matched": res["mIoU_matched"],
            "fitness": 0.5 * (res["AP50"] + res["mIoU"])}


def train(
    data_dir: str | Path | list[str | Path],
    config: str = "yolov3-paddy-lite",
    out_dir: str | Path = "runs/detector",
    *,
    epochs: int = 50,
    batch_size: int = 2,
    img_size: int | str | tuple[int, int] | None = None,
    lr: float = 1e-3,
    lr_patience: int = 2,
    stop_patience: int = 3,
    workers: int = 0,
    max_images: int | None = None,
    max_batches: int | None = None,
    init: str | None = None,
    init_parts: str = "all",
    anchors: str | None = None,
    threads: int | None = 2,
    precision: str = "fp32",
    split_block: int = 1,
    recipe: str | Recipe = "paper",
    val_images: int | None = None,
    resume: bool = True,
    quiet: bool = False,
) -> dict:
    """Train a detector; returns the summary also written to ``out_dir/summary.json``.

    Args:
        data_dir: dataset folder (see datasets.py), or a list of them trained as one (the
            first one's split and seed; see :func:`datasets.read_datasets`).
        config: a name in ``CONFIGS``.
        out_dir: where every output goes (created). epochs: maximum epochs.
        batch_size: images per step (the paper: 2; on 2 CPU cores 2 and 8 give the same
            images per second, and 2 takes more steps per epoch).
        img_size: input side, ``"WxH"`` or ``(W, H)`` (multiples of 32; default the
            config's 416 square). A 4:3 input (``512x384``) fits 640×480 frames without
            padding; the anchors refer to the width.
        lr, lr_patience, stop_patience: Adam's start rate, epochs without validation
            improvement before halving it, and before stopping.
        workers: DataLoader worker processes. max_images: use only this many images.
        max_batches: batches per epoch (``--steps-per-epoch``), drawn afresh from the
            shuffled pool each epoch; it also caps the validation batches.
        init: weights file to start from (tensors matching by name and shape are copied:
            transfer learning; a wider model of the same layout starts computing the
            file's function, see widen.py). init_parts: ``all`` or ``backbone`` (copy
            only the backbone's tensors; the head starts fresh).
        anchors: ``kmeans`` (over the training labels, k = 3 per scale), ``config``, or
            ``init`` (the ``init`` file's own, rescaled to this input size, so that
            fine-tuning keeps what its boxes are relative to). Default: ``init`` when
            ``init`` is given and has as many scales, else ``kmeans``.
        threads: torch intra-op threads. precision: ``fp32``, or ``bf16`` for bfloat16
            autocast (mixed precision: float32 weights and loss), which on a CPU with native
            bfloat16 (AVX512-BF16 / AMX) trains the lite model about 1.5–2× faster.
        split_block: split the data in runs of this many consecutive images rather than
            single images (see :func:`datasets.split_samples`; 12 = one episode of
            ``paddysim dataset``'s default), so that near-duplicate frames do not straddle
            the validation split. 1 (the paper's random split) is the default.
        recipe: ``paper`` or ``sim`` (recipe.py), or a :class:`Recipe` with switches.
        val_images: validate on this many images (whole runs of ``split_block``) and train
            on the rest, instead of the dataset's ``split`` fraction (a simulator's data is
            plentiful: 35 % of it is more validation than needed).
        resume: continue from ``out_dir/last.pt``.
        quiet: no progress bar or per-epoch lines.

    Returns:
        dict with ``best_epoch``, ``best_val_loss``, ``best_val_per_scale``, ``epochs_run``,
        ``stopped_early``, ``resumed_from`` and ``paths`` (weights, checkpoint, csv, png, summary).
    """
    bf16 = check_precision(precision, "--precision") == "bf16"
    rec_ = make_recipe(recipe) if isinstance(recipe, str) else recipe
    if threads:
        torch.set_num_threads(int(threads))
    if init_parts not in INIT_PARTS:
        raise InputError(f"--init-parts {init_parts!r}: choose one of {', '.join(INIT_PARTS)}.")
    if init_parts != "all" and init is None:
        raise InputError(f"--init-parts {init_parts}: needs --init, the weights file to copy from.")
    cfg = dataclasses.replace(get_config(config), xy_scale=rec_.xy_scale)
    size_wh = parse_input_size(img_size or cfg.input_size)
    size = size_wh[0]  # the width: what the anchors refer to
    out = Path(out_dir)
    paths = {"weights": out / "best.pt", "checkpoint": out / "last.pt", "csv": out / "history.csv",
             "png": out / "loss.png", "summary": out / "summary.json"}
    spec = read_datasets(data_dir)
    if len(spec.names) != cfg.num_classes:
        raise InputError(f"{spec.root / 'dataset.yaml'}: field 'names' has {len(spec.names)} classes; "
                         f"config {cfg.name!r} predicts {cfg.num_classes}.")
    train_s, val_s = split_samples(spec, max_images, split_block, val_images)
    out.mkdir(parents=True, exist_ok=True)
    state = (_load_checkpoint(paths["checkpoint"], cfg.name, size_wh, split_block, rec_.name)
             if resume else None)
    if state is not None:
        model = YOLOv3(cfg, state["model"]["anchors"], *size_wh)
        model.load_state_dict(state["model"]["state_dict"])
    else:
        source = load_weights(init)[0] if init else None
        model = build_model(cfg, _choose_anchors(cfg, train_s, spec.names, size, anchors,
                                                 spec.seed, source, init), *size_wh)
        if source is not None:
            n = _transfer(model, source, init_parts)
            if not quiet:
                print(f"init: copied {n} tensors from {init}", file=sys.stderr)
    optimizer = torch.optim.Adam(model.parameters(), lr=lr)
    ema = ModelEMA(model) if rec_.ema else None
    rec = {"epoch": 0, "lr": lr, "best_val": math.inf, "best_epoch": 0, "bad": 0, "lr_bad": 0,
           "history": [], "stopped": False, "step": 0}
    if state is not None:
        optimizer.load_state_dict(state["optimizer"])
        rec.update({k: state[k] for k in rec if k in state})
        torch.set_rng_state(state["torch_rng"])
        if ema is not None and "ema" in state:
            ema.load_state_dict(state["ema"])
    resumed_from = rec["epoch"] if state is not None else None
    train_ds = DetectionDataset(train_s, spec.names, size_wh, augment=True, seed=spec.seed,
                                aug=rec_.augment)
    val_ds = DetectionDataset(val_s, spec.names, size_wh)
    drop_last = len(train_ds) > batch_size
    steps_per_epoch = len(train_ds) // batch_size if drop_last else 1
    if max_batches is not None:
        steps_per_epoch = min(steps_per_epoch, max_batches)
    total_steps = steps_per_epoch * epochs

    warmup = min(rec_.warmup_steps, total_steps // 10)  # short runs: 10 %

    def set_rate() -> None:
        rate = cosine_lr(rec["step"], total_steps, lr, warmup)
        for group in optimizer.param_groups:
            group["lr"] = rate

    def stepped() -> None:
        rec["step"] += 1
        if ema is not None:
            ema.update(model)

    while not rec["stopped"] and rec["epoch"] < epochs:
        epoch = rec["epoch"] + 1
        train_ds.epoch = epoch
        for group in optimizer.param_groups:
            group["lr"] = rec["lr"]
        gen = torch.Generator().manual_seed(spec.seed * 1000 + epoch)
        loader = DataLoader(train_ds, batch_size, shuffle=True, collate_fn=collate,
                            num_workers=workers, generator=gen, drop_last=drop_last)
        vloader = DataLoader(val_ds, batch_size, collate_fn=collate, num_workers=workers)
        t0 = time.perf_counter()
        tr = _run_epoch(model, loader, optimizer, max_batches, f"epoch {epoch}/{epochs} train",
                        quiet, bf16, rec_, set_rate if rec_.schedule == "cosine" else None,
                        stepped, MultiScale(rec_.multi_scale, spec.seed * 1000 + epoch + 1)
                        if rec_.multi_scale else None)
        judged = ema.module if ema is not None else model
        va = _run_epoch(judged, vloader, None, max_batches, f"epoch {epoch}/{epochs} val", quiet,
                        bf16, rec_)
        if rec_.select == "val_metrics":
            va.update(_val_metrics(judged, val_s, spec.names, size_wh, precision))
            figure = -va["fitness"]  # lower is better, like a loss
        else:
            figure = va["loss"]
        row = {"epoch": epoch, "lr": optimizer.param_groups[0]["lr"],
               "seconds": round(time.perf_counter() - t0, 2),
               **{f"train_{k}": v for k, v in tr.items()}, **{f"val_{k}": v for k, v in va.items()}}
        rec["history"].append(row)
        if figure < rec["best_val"]:
            rec.update(best_val=figure, best_epoch=epoch, bad=0, lr_bad=0)
            save_weights(judged, paths["weights"], spec.names,
                         meta={"epoch": epoch, "val_loss": va["loss"],
                               "img_size": size_wh[0], "img_height": size_wh[1],
                               "precision": precision, "recipe": rec_.name,
                               **({"val_fitness": va["fitness"]} if "fitness" in va else {})})
        elif rec_.schedule == "plateau":
            rec["bad"] += 1
            rec["lr_bad"] += 1
            if rec["lr_bad"] >= lr_patience:
                rec["lr"] *= 0.5
                rec["lr_bad"] = 0
            rec["stopped"] = rec_.early_stop and rec["bad"] >= stop_patience
        rec["epoch"] = epoch
        write_csv(paths["csv"], rec["history"], cfg.num_scales)
        plot_losses(paths["png"], rec["history"], cfg.num_scales, f"{cfg.name} loss")
        _save_checkpoint(paths["checkpoint"], model, optimizer, rec, spec.names, cfg.name, size_wh,
                         split_block, rec_.name, ema)
        if not quiet:
            extra = (f" val AP50 {va['AP50']:.3f} mIoU {va['mIoU']:.3f} matched "
                     f"{va['mIoU_matched']:.3f}" if "fitness" in va else "")
            print(f"epoch {epoch}: loss {tr['loss']:.4f} val_loss {va['loss']:.4f}{extra} "
                  f"lr {row['lr']:.2e} ({row['seconds']:.0f} s)", file=sys.stderr)
    return _write_summary(paths, rec, cfg.name, size_wh, resumed_from, epochs,
                          precision, split_block, rec_)


def _save_checkpoint(path, model, optimizer, rec, names, config_name: str, size: tuple[int, int],
                     split_block: int, recipe: str = "paper", ema: ModelEMA | None = None) -> None:
    extra = {"ema": ema.state_dict()} if ema is not None else {}
    atomic_torch_save({"format": CHECKPOINT_FORMAT, "config_name": config_name,
                       "img_size": size[0], "img_height": size[1],
                       "split_block": split_block, "recipe": recipe,
                       "model": weights_dict(model, names), "optimizer": optimizer.state_dict(),
                       "torch_rng": torch.get_rng_state(), **extra, **rec}, path)


def _load_checkpoint(path: Path, config_name: str, size: tuple[int, int], split_block: int = 1,
                     recipe: str = "paper") -> dict | None:
    """The checkpoint in ``path`` if any; one of another config, size or split is an InputError."""
    if not path.is_file():
        return None
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception:
        raise InputError(f"{path}: checkpoint is unreadable (truncated?); delete it or pass --no-resume.") from None
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        raise InputError(f"{path}: not a training checkpoint (field 'format'); delete it or pass --no-resume.")
    saved = (state.get("img_size"), state.get("img_height", state.get("img_size")))
    if state.get("config_name") != config_name or saved != tuple(size):
        there = size_text(*saved) if None not in saved else "?"
        raise InputError(
            f"{path}: checkpoint is for config {state.get('config_name')!r} at {there} px, "
            f"not {config_name!r} at {size_text(*size)} px; use another --out or pass --no-resume."
        )
    if state.get("split_block", 1) != split_block:  # another split: other validation images
        raise InputError(
            f"{path}: checkpoint was trained with --split-block {state.get('split_block', 1)}, "
            f"not {split_block}; use the same value, another --out, or pass --no-resume."
        )
    if state.get("recipe", "paper") != recipe:
        raise InputError(
            f"{path}: checkpoint was trained with --recipe {state.get('recipe', 'paper')}, not "
            f"{recipe}; use the same recipe, another --out, or pass --no-resume."
        )
    return state


def _write_summary(paths: dict, rec: dict, config_name: str, size: tuple[int, int], resumed_from,
                   epochs: int,
                   precision: str, split_block: int, recipe: Recipe | None = None) -> dict:
    best = next((r for r in rec["history"] if r["epoch"] == rec["best_epoch"]), {})
    per_scale = {k[len("val_"):]: v for k, v in best.items() if k.startswith("val_output_") and k.endswith("_loss")}
    summary = {
        "config": config_name, "img_size": size[0], "img_height": size[1], "precision": precision,
        "split_block": split_block, "best_epoch": rec["best_epoch"],
        "recipe": recipe.describe() if recipe is not None else {"name": "paper"},
        "best_val_loss": best.get("val_loss"),
        "best_val_metrics": {k: best[f"val_{k}"] for k in ("AP50", "mIoU", "mIoU_matched",
                                                            "fitness") if f"val_{k}" in best},
        "best_val_per_scale": per_scale, "epochs_run": rec["epoch"], "max_epochs": epochs,
        "stopped_early": bool(rec["stopped"]), "resumed_from": resumed_from, "final_lr": rec["lr"],
        "paths": {k: str(v) for k, v in paths.items()},
    }
    write_text_atomic(paths["summary"], json.dumps(summary, indent=2))
    return summary
