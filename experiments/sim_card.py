"""The note of a ``--recipe sim`` fine-tuning (the ``paddy-lite-sim`` stage of ``make
models``): its recipe, the held-out figures by class and box height and the A/B rows; and
the held-out table rows the shipped card shares."""

from __future__ import annotations

import csv
import json
from pathlib import Path


def _eval_row(label: str, r: dict) -> str:
    pc, ph = r["per_class"], r["per_height"]
    return (f"| {label} | {r['mIoU']:.3f} | {r['mIoU_matched']:.3f} | {r['AP50']:.3f} | "
            f"{pc['person']['AP50']:.3f} | {pc['water_buffalo']['AP50']:.3f} | "
            + " | ".join(f"{ph[b]['AP50']:.3f} / {ph[b]['mIoU_matched']:.3f}"
                         for b in ("<24", "24-64", ">=64")) + " |")


_EVAL_HEAD = ["| | strict mIoU | matched mIoU | AP50 | AP50 person | AP50 buffalo | "
              "<24 px AP50 / matched | 24-64 px | >=64 px |",
              "|---|---|---|---|---|---|---|---|---|"]
_AB_LABELS = {"shipped": "start: the -d file, untrained", "paper": "paper recipe",
              "sim": "**sim recipe**", "sim-single": "sim, one anchor at one cell "
              "(`--assign single`)", "sim-noaug": "sim, flips only (`--no-mosaic --no-affine "
              "--no-hsv`)", "sim-noema": "sim, live weights instead of the average (its "
              "`last.pt`)"}


def write_sim_card(data: Path, path: Path, log: dict, pool_images: int) -> None:
    """The note of a ``--recipe sim`` fine-tuning (``data/yolov3-paddy-lite-sim``): its
    recipe, the held-out figures by class and box height and the A/B rows, written to
    ``path``. Ships nothing."""
    train_dir = data / "yolov3-paddy-lite-sim"
    summary = json.loads((train_dir / "summary.json").read_text())
    with open(train_dir / "history.csv") as fh:
        rows = list(csv.DictReader(fh))
    minutes = sum(float(r["seconds"]) for r in rows) / 60
    best = summary["best_val_metrics"]
    lines = [
        "# The 416 px sim-recipe stage (`yolov3-paddy-lite-sim`)", "",
        "- **Network**: `yolov3-paddy-lite` (improved, 2 scales (13, 26)), input "
        f"{summary['img_size']} px, box centres decode with `xy_scale` 2 (see "
        "`perception/detector/decode.py`).",
        f"- **Recipe**: `sim` (`perception/detector/recipe.py`): `{log['paddy-lite-sim']['command']}`.",
        f"- **Data**: `{log['data-sim']['command']}` — {pool_images} images of "
        f"{pool_images // 3} fresh randomised scenes, 3 frames each; validation on 300 "
        "images of whole scenes (`--split-block 3`).",
        "- **Started from** the `-d` stage.",
        f"- **Epochs**: {summary['epochs_run']} (cosine schedule over {summary['max_epochs']}), "
        f"best epoch {summary['best_epoch']} by validation AP50 / strict mIoU "
        f"({best.get('AP50', 0):.3f} / {best.get('mIoU', 0):.3f}, matched "
        f"{best.get('mIoU_matched', 0):.3f}); {minutes:.0f} min on 2 CPU cores in "
        f"{summary['precision']} (shared with other work).", "",
    ]
    heldout = data / "heldout-3-eval.json"
    if heldout.exists() and "heldout-3-eval" in log:
        res = json.loads(heldout.read_text())["results"]
        lines += [f"## Held-out figures ({res[0]['images']} images of unseen scenes, "
                  f"`{log['heldout-3']['command']}`)", "",
                  f"`{log['heldout-3-eval']['command']}`", "", *_EVAL_HEAD,
                  _eval_row("previous file (`-d`)", res[0]), _eval_row("**this file**", res[-1]),
                  ""]
    ab_rows = [(k, data / "ab" / f"{k}-eval.json") for k in _AB_LABELS]
    ab_rows = [(k, p) for k, p in ab_rows if p.exists()]
    if ab_rows:
        lines += ["## A/B rows: one change each, the same budget from the same start", "",
                  "Each row trains one epoch (300 steps of 8 images: 2,400 images of "
                  f"`{log.get('ab-data', {}).get('command', 'ab-data')}`, validation 200) "
                  "from the `-d` file and is scored on the held-out set above "
                  f"(`python -m experiments.lab --step ab-…`; e.g. "
                  f"`{log.get('ab-sim', {}).get('command', '')}`).", "", *_EVAL_HEAD]
        for k, p in ab_rows:
            lines.append(_eval_row(_AB_LABELS[k], json.loads(p.read_text())["results"][0]))
        lines.append("")
    path.write_text("\n".join(lines))
