"""The card of the shipped detector, the 4:3 stage (``make models``' ``paddy-lite-43``):
the sim-recipe file fine-tuned at a 512×384 input. Its recipe, per-epoch validation and
held-out figures on the card template; the findings measured beside it stay in the
committed notes (``NOTES``) and the earlier stages in ``STAGES``, which the card links."""

from __future__ import annotations

import json
from pathlib import Path

import torch

from experiments.card import card_text
from experiments.sim_card import _EVAL_HEAD, _eval_row

STAGE_DIR = "yolov3-paddy-lite-43"
NOTES = "notes/sim43.md"  # under the models folder
STAGES = "notes/yolov3-paddy-lite-stages.md"  # under the models folder
TITLE = "Model card: `yolov3-paddy-lite.pt`"
LIMITS = [
    "- Trained and scored on simulated frames only; nothing here is measured on real "
    "footage.",
    "- Below the detection goals: matched mIoU 0.814 (goal 0.85), strict 0.724 (0.80), "
    "AP50 0.822 (0.93 per class) on seed 5001.",
    "- A band's AP50 moves by ±0.03 from one 300-image set to another, so per-band "
    "differences smaller than that are within the spread.",
    "- Small figures are the weak band: AP50 0.613 under 24 px box height.",
    "- Speed depends on the host: [the notes](notes/sim43.md) give the bench figures and "
    "the host they were measured on.",
]


def _epoch_rows(checkpoint: Path) -> list[str]:
    """One table row per epoch from the checkpoint's history (validation on 300 images)."""
    state = torch.load(checkpoint, map_location="cpu", weights_only=True)
    rows = ["| epoch | lr at its end | train loss | val AP50 | val strict mIoU | val matched "
            "mIoU | minutes |", "|---|---|---|---|---|---|---|"]
    for r in state.get("history", []):
        rows.append(f"| {r['epoch']} | {r['lr']:.2e} | {r['train_loss']:.4f} | "
                    f"{r.get('val_AP50', float('nan')):.3f} | {r.get('val_mIoU', float('nan')):.3f} | "
                    f"{r.get('val_mIoU_matched', float('nan')):.3f} | {r['seconds'] / 60:.1f} |")
    return rows


def _heldout(data: Path, log: dict, seed: int, n: int, w: int, h: int) -> list[str]:
    """The held-out table of seed ``seed`` (``heldout-N-eval-43``) with its commands."""
    path = data / f"heldout-{n}-eval-43.json"
    if not path.exists():
        return []
    res = json.loads(path.read_text())["results"]
    command = log.get(f"heldout-{n}-eval-43", {}).get(
        "command", f"make models (step heldout-{n}-eval-43)")
    made = log.get(f"heldout-{n}", {}).get("command", f"make models (step heldout-{n})")
    return [f"Held out, {res[0]['images']} images of unseen scenes, seed {seed} (`{made}`), "
            f"measured with `{command}`:", "", *_EVAL_HEAD,
            _eval_row("the 416 px file it started from", res[0]),
            _eval_row(f"**this file ({w}×{h})**", res[-1]), ""]


def _int8(data: Path, log: dict) -> list[str]:
    """The int8 model's held-out cost beside fp32 under onnxruntime (steps
    ``heldout-N-eval-{fp32,int8}-ort``), with the commands that made and scored it."""
    rows, commands = [], []
    for seed, n in ((5001, 3), (5002, 4)):
        paths = [data / f"heldout-{n}-eval-{p}-ort.json" for p in ("fp32", "int8")]
        if not all(p.exists() for p in paths):
            continue
        fp32, int8 = (json.loads(p.read_text())["results"][0] for p in paths)
        rows += [_eval_row(f"seed {seed}, fp32 (onnxruntime)", fp32),
                 _eval_row(f"seed {seed}, **int8**", int8),
                 f"| seed {seed}, int8 − fp32 | {int8['mIoU'] - fp32['mIoU']:+.3f} | "
                 f"{int8['mIoU_matched'] - fp32['mIoU_matched']:+.3f} | "
                 f"{int8['AP50'] - fp32['AP50']:+.3f} | | | | | |"]
        commands += [log.get(f"heldout-{n}-eval-{p}-ort", {}).get(
            "command", f"make models (step heldout-{n}-eval-{p}-ort)") for p in ("fp32", "int8")]
    if not rows:
        return []
    made = log.get("int8-43", {}).get("command", "make models (step int8-43)")
    calib = log.get("calib-41", {}).get("command", "make models (step calib-41)")
    return ["**int8** (`yolov3-paddy-lite-int8.onnx`; the default precision where onnxruntime "
            "runs the network, `detector.precision: auto`; `--set detector.precision=fp32` "
            "runs float): the network in int8 under onnxruntime, static quantization "
            "(per-channel weights, per-tensor activations from min/max over the 200 "
            "calibration frames of unseen scenes; 64 frames lost 0.008 strict mIoU on seed "
            "5002), the stem convolution and the two output convolutions kept float. "
            f"Made with `{made}` from `{calib}`; scored with "
            + ", ".join(f"`{c}`" for c in commands) + ":", "", *_EVAL_HEAD, *rows, "",
            "Its speed beside fp32: `perception bench detector` (`runtimes.one_thread`).", ""]


def write_43_card(data: Path, out: Path, log: dict) -> bool:
    """Write ``out/yolov3-paddy-lite.md`` from ``data/yolov3-paddy-lite-43``; False when
    the stage has not run (nothing is written then). Copies no weights: ``SHIPPED`` in
    ``experiments/models.py`` does."""
    stage = data / STAGE_DIR
    if not (stage / "summary.json").exists():
        return False
    summary = json.loads((stage / "summary.json").read_text())
    best = summary["best_val_metrics"]
    w, h = summary["img_size"], summary.get("img_height", summary["img_size"])
    command = log.get("paddy-lite-43", {}).get("command", "make models (step paddy-lite-43)")
    pools = " and ".join(f"`{log[k]['command']}`" for k in ("data-12", "data-13") if k in log)
    sections = {
        "What it is": [
            "The testbed's detector, loaded by default by `paddysim run` and `perception "
            "track-video`: the paper's improved YOLOv3 at lite width.",
            "",
            f"- **Network**: `yolov3-paddy-lite` (improved, 2 scales: {h // 32}×{w // 32} and "
            f"{h // 16}×{w // 16} cells), input **{w}×{h}** px (4:3: a 640×480 frame fills it "
            "with no letterbox padding, and each object spans 1.23× the pixels per side that "
            "it did in the 416 px file it started from), box centres decode with `xy_scale` 2.",
            "- **Classes**: person, water_buffalo.",
        ],
        "Data": [
            f"{pools or 'Two pools of fresh scenes (seeds 12 and 13)'}: 9,600 images of 3,200 "
            "randomised scenes, 3 frames each, read as one; validation on 300 images of whole "
            "scenes (`--split-block 3`). Each epoch is 560 steps of 8 images drawn afresh "
            "from the pool (`--max-batches 560`): over the run each training image is drawn "
            "about 3 times on average (mosaic adds three partner images to half the draws).",
        ],
        "Recipe": [
            f"`sim`, fine-tuned from the 416 px sim-recipe file: `{command}`.",
            "",
            f"- **Epochs**: {summary['epochs_run']} of {summary['max_epochs']} (cosine over "
            f"all, 300 warm-up steps), best epoch {summary['best_epoch']} by validation AP50 "
            f"+ strict mIoU ({best.get('AP50', 0):.3f} / {best.get('mIoU', 0):.3f}, matched "
            f"{best.get('mIoU_matched', 0):.3f}); {summary['precision']} on 2 CPU cores.",
            "- **Loss curve**: `yolov3-paddy-lite-loss.png`",
            f"- **Earlier stages** (the 416 px chain it descends from): [{STAGES}]({STAGES}).",
        ],
        "Figures": [
            "Validation after each epoch (the weight average), from the training run above:",
            "", *_epoch_rows(stage / "last.pt"), "",
            *_heldout(data, log, 5001, 3, w, h),
            *_heldout(data, log, 5002, 4, w, h),
            *_int8(data, log),
            f"The closed-loop comparison with the 416 px file, speed, box edges and the "
            f"probes measured beside this file (each with its command): [{NOTES}]({NOTES}).",
        ],
        "Limits": LIMITS,
        "How to remake": [
            "`make models` (runs `python -m experiments.models`; about 4 h on 2 CPU cores), "
            "or this stage alone once its inputs exist: `python -m experiments.models --step "
            "data-12 --step data-13 --step paddy-lite-43 --step heldout-3 --step heldout-4 "
            "--step heldout-3-eval-43 --step heldout-4-eval-43`; the int8 file: `--step "
            "calib-41 --step int8-43 --step heldout-3-eval-fp32-ort --step "
            "heldout-3-eval-int8-ort --step heldout-4-eval-fp32-ort --step "
            "heldout-4-eval-int8-ort`.",
        ],
    }
    (out / "yolov3-paddy-lite.md").write_text(card_text(TITLE, sections))
    return True
