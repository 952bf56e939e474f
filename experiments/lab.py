"""The lab's steps: measured beside the shipped chain, never shipped. The A/B rows of the
sim recipe, the earlier stages' held-out scores and the probes of ``experiments/probes.py``
(what caps the 4:3 file: capacity, Table 3 under the sim recipe, input size, objectness
and box weights, repetition, misses, label audits). Their findings are in
``experiments/notes/`` and ``assets/models/notes/``.

``python -m experiments.lab [--data data] --step NAME… | --list | --notes``

Each step runs a project command whose outputs (``--out``, ``--json``) lie under the data
folder; a step that would write anywhere else is refused before anything runs. Run the
chain first (``make models``): most steps start from its files.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from experiments.models import (
    BIN,
    HELDOUT_IMAGES,
    SIM_IMAGES,
    SIM_SEED,
    dataset_cmd,
    evaluate_cmd,
    precision,
    relative,
    run_step,
)
from experiments.probes import probe_steps

AB_IMAGES = 3666  # the A/B rows train one epoch over 2,400 of them
AB_ROWS: dict[str, list[str]] = {
    "sim": ["--recipe", "sim"],
    "paper": ["--recipe", "paper"],
    "sim-single": ["--recipe", "sim", "--assign", "single"],
    "sim-noaug": ["--recipe", "sim", "--no-mosaic", "--no-affine", "--no-hsv"],
}
OUTPUT_FLAGS = ("--out", "--json")
# a second held-out set like the first, rendered by the renderer with culling and level
# of detail (the first was rendered without them; both are kept so figures stay comparable)
HELDOUT2_SEED = 1002


def lab_steps(data: Path) -> dict[str, list[str]]:
    """Step name → command: the A/B rows, the earlier stages' scores and the probes."""
    pd, pc = str(BIN / "paddysim"), str(BIN / "perception")
    d_file = str(data / "yolov3-paddy-lite-d" / "best.pt")
    sim_common = ["--config", "yolov3-paddy-lite", "--split-block", "3", "--batch-size", "8",
                  "--img-size", "416", "--precision", precision(), "--init", d_file, "--quiet"]
    ab: dict[str, list[str]] = {
        "ab-data": dataset_cmd(data, AB_IMAGES, "ab-data", SIM_SEED, 3),
        "ab-shipped-eval": evaluate_cmd(data, "ab/shipped-eval.json", "heldout-3", d_file),
    }
    for row, flags in AB_ROWS.items():
        ab[f"ab-{row}"] = [pc, "train", "--data", str(data / "ab-data"), "--out",
                           str(data / "ab" / row), "--epochs", "1", "--max-images", "2600",
                           "--val-images", "200", *sim_common, *flags]
        ab[f"ab-{row}-eval"] = evaluate_cmd(data, f"ab/{row}-eval.json", "heldout-3",
                                            str(data / "ab" / row / "best.pt"))
    # the sim row without its weight average: the same run's live weights (last.pt)
    ab["ab-sim-noema-eval"] = evaluate_cmd(data, "ab/sim-noema-eval.json", "heldout-3",
                                           str(data / "ab" / "sim" / "last.pt"))
    earlier = {
        "heldout-eval": [pc, "evaluate", "--weights", d_file, "--data", str(data / "heldout"),
                         "--json", str(data / "heldout-eval.json")],
        "heldout-2": dataset_cmd(data, HELDOUT_IMAGES, "heldout-2", HELDOUT2_SEED, 10),
        "heldout-2-eval": [pc, "evaluate", "--weights",
                           str(data / "yolov3-paddy-lite-b" / "best.pt"), "--weights", d_file,
                           "--data", str(data / "heldout-2"), "--json",
                           str(data / "heldout-2-eval.json")],
        "heldout-3-eval": evaluate_cmd(data, "heldout-3-eval.json", "heldout-3", d_file,
                                       str(data / "yolov3-paddy-lite-sim" / "best.pt")),
    }
    return {**earlier, **ab, **probe_steps(data, pc, pd, precision())}


def outside(data: Path, cmd: list[str]) -> list[str]:
    """The output paths of ``cmd`` (after ``--out`` / ``--json``) not under ``data``."""
    root = data.resolve()
    bad = []
    for flag, value in zip(cmd, cmd[1:], strict=False):
        if flag in OUTPUT_FLAGS and not Path(value).resolve().is_relative_to(root):
            bad.append(value)
    return bad


def write_notes(data: Path, log: dict) -> Path | None:
    """The sim-recipe stage's card with its A/B rows, as a note under ``data/notes/``
    (None when that stage has not run)."""
    from experiments.sim_card import write_sim_card

    if not (data / "yolov3-paddy-lite-sim" / "summary.json").exists() \
            or "paddy-lite-sim" not in log:
        return None
    path = data / "notes" / "yolov3-paddy-lite-sim.md"
    path.parent.mkdir(parents=True, exist_ok=True)
    write_sim_card(data, path, log, SIM_IMAGES)
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m experiments.lab", description=__doc__)
    ap.add_argument("--data", default="data")
    ap.add_argument("--step", action="append", default=[], help="run these steps, in order")
    ap.add_argument("--list", action="store_true", help="print the steps and their commands")
    ap.add_argument("--notes", action="store_true",
                    help="write the sim-recipe stage's note under DATA/notes/")
    args = ap.parse_args(argv)
    data = Path(args.data)
    lab = lab_steps(data)
    for name, cmd in lab.items():
        if outside(data, cmd):
            raise SystemExit(f"[lab] step {name} writes outside {data}: {outside(data, cmd)}")
    if args.list:
        for name, cmd in lab.items():
            print(f"{name}: {shlex.join(cmd)}")
        return 0
    unknown = sorted(set(args.step) - set(lab))
    if unknown:
        raise SystemExit(f"[lab] unknown step(s) {unknown}; --list prints them")
    data.mkdir(parents=True, exist_ok=True)
    log_path = data / "models-log.json"
    log = json.loads(log_path.read_text()) if log_path.exists() else {}
    for name in args.step:
        run_step(name, lab[name], log, data)
    if args.notes:
        print(f"[lab] note: {write_notes(data, relative(log)) or 'the sim stage has not run'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
