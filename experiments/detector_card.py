"""The card of the standard lite detector (``make models``' ``lite`` step), the paper's
Table 3 baseline: its data, recipe, held-out figures and Table 3 in simulation."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from experiments.card import card_text

NAME = "yolov3-lite"
LIMITS = [
    "- Not the testbed's detector: it is the baseline of the paper's Table 3, trained 8 "
    "epochs with the paper's recipe at 416 px, and its held-out figures are far below the "
    "shipped `yolov3-paddy-lite.pt`.",
    "- Trained and scored on simulated frames only.",
    "- Speed figures were taken on a shared machine: compare them within one table.",
]


def _figures(data: Path, log: dict) -> list[str]:
    """The held-out table of this file and Table 3 (both lite detectors, 8 epochs)."""
    path = data / "table3.json"
    if not path.exists() or "table3" not in log:
        return ["Not measured yet: `python -m experiments.models --step table3`."]
    table = json.loads(path.read_text())
    ev = next((r for r in table["results"] if r["config"] == NAME), None)
    lines = []
    if ev:
        lines += [f"Held out, {ev['images']} images (`{log['heldout']['command']}`), measured "
                  f"with `{log['table3']['command']}`:", "",
                  "| | strict mIoU | matched mIoU | AP50 | precision | recall |",
                  "|---|---|---|---|---|---|",
                  f"| all | {ev['mIoU']:.3f} | {ev['mIoU_matched']:.3f} | {ev['AP50']:.3f} | "
                  f"{ev['precision']:.3f} | {ev['recall']:.3f} |"]
        for cls in ("person", "water_buffalo"):
            c = ev["per_class"][cls]
            lines.append(f"| {cls} | {c['mIoU']:.3f} | {c['mIoU_matched']:.3f} | "
                         f"{c['AP50']:.3f} | {c['precision']:.3f} | {c['recall']:.3f} |")
        lines += ["", f"Median {ev['ms_per_image']} ms per 640x480 image ({ev['fps']} FPS, 2 "
                  "threads, including letterbox and NMS; the machine was shared).", ""]
    if len(table["results"]) == 2:
        lines += ["Table 3 in simulation (standard vs improved, equal width and training), "
                  "the same command:", "",
                  "| | strict mIoU | matched mIoU | AP50 | FPS |", "|---|---|---|---|---|"]
        for r in table["results"]:
            lines.append(f"| {r['config']} | {r['mIoU']:.3f} | {r['mIoU_matched']:.3f} | "
                         f"{r['AP50']:.3f} | {r['fps']} |")
        lines += ["", f"Speed ratio improved / standard: "
                  f"{table['speed_ratio_second_over_first']}; mIoU improved − standard: "
                  f"{table['mIoU_difference_second_minus_first']:+.4f}."]
    return lines


def write_lite_card(data: Path, out: Path, log: dict) -> bool:
    """Write ``out/yolov3-lite.md`` from ``data/yolov3-lite``; False when it has not been
    trained (nothing written). Copies no weights."""
    from perception.detector.weights import read_weights_file

    train_dir = data / NAME
    if not (train_dir / "summary.json").exists() or "lite" not in log:
        return False
    summary = json.loads((train_dir / "summary.json").read_text())
    anchors = read_weights_file(train_dir / "best.pt")["anchors"].round().int().tolist()
    with open(train_dir / "history.csv") as fh:
        rows = list(csv.DictReader(fh))
    train_min = sum(float(r["seconds"]) for r in rows) / 60
    sections = {
        "What it is": [
            f"- **Network**: `{NAME}` (standard, 3 scales (13, 26, 52)), input "
            f"{summary['img_size']} px, classes person, water_buffalo: the standard YOLOv3 "
            "head at lite width, the baseline the improved two-scale model is compared with.",
        ],
        "Data": [
            f"`{log['data']['command']}` (seed 1); the trainer's seeded 65 % / 35 % split.",
        ],
        "Recipe": [
            f"`{log['lite']['command']}` — flips, Adam 1e-3, LR halved after 2 epochs "
            "without validation improvement, early stop after 3, best epoch kept; batch 8 (the "
            "paper used 2; on 2 CPU cores 8 is as fast per image and steadier).",
            "",
            f"- **Anchors** (k-means, 1 − IoU, px at {summary['img_size']}): {anchors}",
            f"- **Epochs run**: {len(rows)} in all (best epoch {summary['best_epoch']}, stopped "
            f"early: {summary['stopped_early']}; in {summary.get('precision', 'fp32')}); "
            f"training time {train_min:.1f} min on 2 CPU cores (shared with other work at times).",
            f"- **Best validation loss**: {summary['best_val_loss']:.3f}; per scale: "
            + ", ".join(f"{k} {v:.3f}" for k, v in summary["best_val_per_scale"].items()),
            f"- **Loss curve**: `{NAME}-loss.png`",
        ],
        "Figures": _figures(data, log),
        "Limits": LIMITS,
        "How to remake": [
            "`make models` (runs `python -m experiments.models`), or this file alone once "
            "the data exist: `python -m experiments.models --step data --step heldout --step "
            "paddy-lite --step snapshot-e8 --step lite --step table3`.",
        ],
    }
    (out / f"{NAME}.md").write_text(card_text(f"Model card: `{NAME}.pt`", sections))
    return True
