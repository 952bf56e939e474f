"""The card of the look-alike appearance encoder (``make models``' ``reid-*`` and
``encoder-*`` steps): data, recipe, re-identification on look-alike scenes of an unseen
seed against the previous file, the histogram and a constant descriptor, and the
identity scenarios in the closed loop with the previous and the shipped detector."""

from __future__ import annotations

import json
from pathlib import Path

from experiments.card import card_text

_LOOP_LABELS = (("cnn", 0, "CNN, previous file"), ("cnn", 1, "**CNN, this file**"),
                ("other", 0, "colour histogram"), ("other", 1, "constant descriptor"))


def _reid_rows(evaluation: dict) -> list[str]:
    labels = ["CNN, previous file (random batches, cosine softmax)",
              "**CNN, this file** (scene batches, softmax + triplet)", "colour histogram",
              "constant descriptor"]
    rows = ["| descriptor | scene rank-1 | scene mAP | all rank-1 | all mAP | ms / 10 crops |",
            "|---|---|---|---|---|---|"]
    for label, r in zip(labels, evaluation["results"], strict=False):
        rows.append(f"| {label} | {r['scene']['rank1']:.3f} | {r['scene']['mAP']:.3f} | "
                    f"{r['all']['rank1']:.3f} | {r['all']['mAP']:.3f} | "
                    f"{r['ms_per_10_crops']:.1f} |")
    return rows


def _loop_rows(data: Path, tag: str) -> list[str]:
    """One row per scenario: IDSW / IDF1 of each descriptor with detector ``tag``."""
    tables = {}
    for what in ("cnn", "other"):
        path = data / "encoder-loop" / f"{tag}-{what}" / "compare.json"
        if not path.exists():
            return []
        tables[what] = json.loads(path.read_text())
    head = "| scenario | " + " | ".join(label for _, _, label in _LOOP_LABELS) + " |"
    rows = [head, "|---" * (len(_LOOP_LABELS) + 1) + "|"]
    settings = {w: [f"{t['key']}={v}" for v in t["values"]] for w, t in tables.items()}
    scenarios = [r["scenario"] for r in tables["cnn"]["rows"]
                 if r["setting"] == settings["cnn"][0]]
    total = {i: [0, 0.0] for i in range(len(_LOOP_LABELS))}
    for sc in scenarios:
        cells = []
        for i, (what, k, _) in enumerate(_LOOP_LABELS):
            setting = settings[what][k]
            r = next(r for r in tables[what]["rows"]
                     if r["scenario"] == sc and r["setting"] == setting)
            cells.append(f"{r['IDSW']} / {r['IDF1']:.3f}")
            total[i][0] += r["IDSW"]
            total[i][1] += r["IDF1"] / len(scenarios)
        rows.append(f"| {sc} | " + " | ".join(cells) + " |")
    rows.append("| **all** (IDSW summed, mean IDF1) | "
                + " | ".join(f"{n} / {f:.3f}" for n, f in total.values()) + " |")
    return rows


LIMITS = [
    "- Measured on simulated look-alike scenes only.",
    "- In the closed loop deep SORT gains little from it: with the 416 px sim-recipe "
    "detector the "
    "look-alike file makes 5 ID switches over the five identity scenes against 4 for the "
    "previous file, 2 for a colour histogram and 5 for a constant descriptor (table above).",
    "- One call on 10 crops takes about 250 ms on 1 thread of a shared CPU, 100× the "
    "colour histogram.",
]


def write_encoder_card(data: Path, out: Path, log: dict) -> bool:
    """Write ``out/encoder.md`` from ``data/encoder-lookalike`` and its evaluations; False
    when that step has not run (nothing written). Copies no weights."""
    train_dir = data / "encoder-lookalike"
    if not (train_dir / "metrics.json").exists() or "encoder-lookalike" not in log \
            or not (data / "encoder-eval.json").exists():
        return False
    metrics = json.loads((train_dir / "metrics.json").read_text())
    evaluation = json.loads((data / "encoder-eval.json").read_text())
    wall = log.get("encoder-lookalike", {}).get("wall_s")
    held = metrics.get("reid_held_out") or {}
    figures = [
        "**Re-identification on look-alike scenes of an unseen seed**: "
        f"`{log['reid-heldout']['command']}`, scored by `{log['encoder-eval']['command']}`. "
        "Each crop queries the crops of its own scene (its look-alikes and its own "
        f"identity {evaluation['min_gap']} or more frames away); *all*: every crop of the set. "
        "ms / 10 crops: one call on 10 boxes of a 640 × 480 frame, 1 thread, median (the "
        "machine was shared: compare within the column).", "",
        *_reid_rows(evaluation), "",
    ]
    for tag, label in (("d", "the previous detector (the `-d` file)"),
                       ("sim", "the 416 px sim-recipe detector")):
        rows = _loop_rows(data, tag)
        if rows:
            cmds = [log[k]["command"] for k in (f"encoder-loop-{tag}-cnn",
                                                f"encoder-loop-{tag}-other") if k in log]
            figures += [f"**Closed loop with {label}**: IDSW / IDF1, deep SORT, from", "",
                        *(f"- `{c}`" for c in cmds), "", *rows, ""]
    sections = {
        "What it is": [
            "The deep SORT appearance descriptor at full width, the teacher of the shipped `encoder-small.pt` and opt-in (`--set encoder.weights=assets/models/encoder.pt`): a 128-D descriptor of a 128 × 64 crop "
            "(`perception/appearance/encoder.py`), trained to tell look-alikes apart: actors "
            "of one scene in one outfit or coat, told apart only by height, build, sleeves, "
            "rolled trousers, socks and horns.",
        ],
        "Data": [
            f"`{log['reid-data']['command']}` — crops of look-alike scenes "
            f"({metrics['identities']} identities, one identity = one actor in one scene), cut "
            "as the tracker cuts them (widened to 1:2 about the box).",
        ],
        "Recipe": [
            f"`{log['encoder-lookalike']['command']}`"
            + (f"; {wall / 60:.1f} min on 2 CPU cores (shared)." if wall else "."),
            "It starts from the previous file (the `encoder` step: random batches, cosine "
            "softmax, tight crops of plain scenes) and trains on batches of whole scenes, so "
            "that each identity's hardest negatives are its look-alikes (batch-hard triplet, "
            "margin 0.3, plus the cosine-softmax classifier).",
            "",
            f"- **Loss per epoch**: {[round(x, 3) for x in metrics.get('loss_per_epoch', [])]}",
            f"- **Held-out identities of the training seed** ({metrics['held_out_identities']}): "
            f"scene rank-1 {held.get('rank1', float('nan')):.3f}, mAP "
            f"{held.get('mAP', float('nan')):.3f}.",
        ],
        "Figures": figures,
        "Limits": LIMITS,
        "How to remake": [
            "`make models` (runs `python -m experiments.models`), or the encoder alone once "
            "the training data exist: steps `encoder`, `reid-heldout`, `reid-data`, "
            "`encoder-lookalike`, `encoder-eval`, `encoder-loop-*` (`python -m "
            "experiments.models --step NAME …`).",
        ],
    }
    (out / "encoder.md").write_text(
        card_text("Model card: `encoder.pt` (deep SORT appearance descriptor, opt-in)", sections))
    return True
