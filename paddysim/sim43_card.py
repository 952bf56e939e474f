"""The model card of the 4:3 stage (``make models``' ``paddy-lite-43``): the sim-recipe
file fine-tuned at a 512×384 input. Ships its weights, puts its recipe, per-epoch
validation and held-out figures first, and keeps the card of the 416 px file below."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import torch

from paddysim.sim_card import _EVAL_HEAD, _eval_row

STAGE_DIR = "yolov3-paddy-lite-43"
NOTES = "notes/sim43.md"  # under the models folder
MARKER = "## The stage before: the 416 px sim-recipe file\n\n"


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


def write_43_card(data: Path, out: Path, log: dict) -> bool:
    """Ship ``data/yolov3-paddy-lite-43/best.pt`` with its card; False when the stage has
    not run (nothing is written then)."""
    stage = data / STAGE_DIR
    if not (stage / "summary.json").exists():
        return False
    summary = json.loads((stage / "summary.json").read_text())
    card = out / "yolov3-paddy-lite.md"
    text = card.read_text()
    if MARKER in text:
        before = text.split(MARKER, 1)[1]
    else:  # the 416 px file's own card, less its title
        before = text.split("\n", 2)[2] if text.startswith("# ") else text
    shutil.copyfile(stage / "best.pt", out / "yolov3-paddy-lite.pt")
    shutil.copyfile(stage / "loss.png", out / "yolov3-paddy-lite-loss.png")
    best = summary["best_val_metrics"]
    w, h = summary["img_size"], summary.get("img_height", summary["img_size"])
    command = log.get("paddy-lite-43", {}).get("command", "make models --step paddy-lite-43")
    pools = " and ".join(f"`{log[k]['command']}`" for k in ("data-12", "data-13") if k in log)
    lines = [
        "# Model card: `yolov3-paddy-lite.pt`", "",
        f"- **Network**: `yolov3-paddy-lite` (improved, 2 scales: {h // 32}×{w // 32} and "
        f"{h // 16}×{w // 16} cells), input **{w}×{h}** px (4:3: a 640×480 frame fills it with "
        "no letterbox padding, and each object spans 1.23× the pixels per side that it did in "
        "the 416 px file below), box centres decode with `xy_scale` 2.",
        f"- **Recipe**: `sim`, fine-tuned from the 416 px file below: `{command}`.",
        f"- **Data**: {pools or 'two pools of fresh scenes (seeds 12 and 13)'}: 9,600 images "
        "of 3,200 randomised scenes, 3 frames each, read as one; validation on 300 images of "
        "whole scenes (`--split-block 3`). Each epoch is 560 steps of 8 images drawn afresh "
        "from the pool (`--max-batches 560`): over the run each training image is drawn about "
        "3 times on average (mosaic adds three partner images to half the draws).",
        f"- **Epochs**: {summary['epochs_run']} of {summary['max_epochs']} (cosine over all, "
        f"300 warm-up steps), best epoch {summary['best_epoch']} by validation AP50 + strict "
        f"mIoU ({best.get('AP50', 0):.3f} / {best.get('mIoU', 0):.3f}, matched "
        f"{best.get('mIoU_matched', 0):.3f}); {summary['precision']} on 2 CPU cores.",
        "- **Loss curve**: `yolov3-paddy-lite-loss.png`", "",
        "Validation after each epoch (the weight average):", "", *_epoch_rows(stage / "last.pt"),
        "",
    ]
    heldout = data / "heldout-3-eval-43.json"
    if heldout.exists():
        res = json.loads(heldout.read_text())["results"]
        command = log.get("heldout-3-eval-43", {}).get("command", "make models --step "
                                                                 "heldout-3-eval-43")
        lines += [f"## Held-out figures ({res[0]['images']} images of unseen scenes, seed 5001)",
                  "", f"`{command}`", "", *_EVAL_HEAD,
                  _eval_row("the 416 px file (below)", res[0]),
                  _eval_row(f"**this file ({w}×{h})**", res[-1]), ""]
    second = data / "heldout-4-eval-43.json"
    if second.exists():
        res = json.loads(second.read_text())["results"]
        command = log.get("heldout-4-eval-43", {}).get("command", "make models --step "
                                                                 "heldout-4-eval-43")
        lines += [f"A second held-out set ({res[0]['images']} images, seed 5002, "
                  f"`{log.get('heldout-4', {}).get('command', 'make models --step heldout-4')}`): "
                  f"`{command}`", "", *_EVAL_HEAD,
                  _eval_row("the 416 px file (below)", res[0]),
                  _eval_row(f"**this file ({w}×{h})**", res[-1]), ""]
    # findings measured beside the chain; committed, so a fresh clone's card keeps them
    notes = out / NOTES
    if notes.exists():
        lines += [notes.read_text().strip(), ""]
    lines += [MARKER.rstrip("\n"), "", before]
    card.write_text("\n".join(lines))
    return True
