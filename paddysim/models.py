"""Remake the shipped models from scratch (``make models``): generate the data, train the
improved and the standard lite detectors and the appearance encoder, measure them on
held-out data, and write the weights with their model cards into ``assets/models/``.

``python -m paddysim.models [--data data] [--out assets/models] [--step NAME]``

Every step is a project command (recorded verbatim in the cards) and is resumable: the
dataset generator and the trainer pick up where a killed run stopped.
"""

from __future__ import annotations

import argparse
import csv
import json
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

from paddysim.encoder_card import write_encoder_card, write_first_encoder_card
from paddysim.models_probes import probe_steps
from paddysim.sim43_card import write_43_card
from paddysim.sim_card import write_sim_card

BIN = Path(sys.executable).parent
TRAIN_IMAGES, HELDOUT_IMAGES = 2400, 400
TRAIN_SEED, HELDOUT_SEED = 1, 1001
# a second held-out set, rendered after the renderer's culling and level-of-detail changes
# (the first was rendered before them; both are kept so that figures stay comparable)
HELDOUT2_SEED = 1002
EPOCHS, BATCH, IMG = 8, 8, 416  # both detectors: the Table 3 comparison at equal training
MORE_EPOCHS = 16  # the improved model trains on from epoch 8 to here
# ... then is fine-tuned on a second, larger dataset (its validation loss had levelled off
# on the first): this is the shipped yolov3-paddy-lite
FINETUNE_IMAGES, FINETUNE_SEED, FINETUNE_EPOCHS = 4800, 2, 14
# ... whose validation loss was still falling at its last epoch: it trains on from its best
# epoch at the learning rate it had reached, in bfloat16 where the CPU has it (1.7x faster)
POLISH_EPOCHS, POLISH_LR = 14, "2.5e-4"
# ... and, as it then over-fitted (training loss falling, validation loss not), on a third
# dataset of new scenes: this is the shipped yolov3-paddy-lite
THIRD_IMAGES, THIRD_SEED = 4800, 3
# The sim recipe (perception train --recipe sim, #14): fine-tuned from the -d file on a
# pool of fresh scenes at 3 frames per episode (the first 1771 episodes of seed 11), scored
# on a third held-out set at 5 frames per episode. Its A/B rows train for one epoch over
# the same 2,400 images (of the pool's first 1222 episodes) from the same start.
SIM_IMAGES, SIM_SEED, SIM_EPOCHS = 5313, 11, 11
HELDOUT3_IMAGES, HELDOUT3_SEED = 300, 5001
AB_IMAGES = 3666
# The look-alike appearance encoder (#15): fine-tuned from the `encoder` step's file on
# crops of look-alike scenes (paddysim dataset --lookalikes), P x K batches of whole scenes
# and cosine softmax + batch-hard triplet; scored on look-alike scenes of an unseen seed
# and in the closed loop on the identity scenarios with the previous and the shipped
# detector (the -d file and the sim-recipe one).
REID_IMAGES, REID_SEED = 2400, 21
REID_HELDOUT_IMAGES, REID_HELDOUT_SEED = 720, 5021
REID_EPOCHS, REID_LR = "10", "3e-4"
IDENTITY_SCENES = ("identity_crew_row,identity_herd,identity_cross_return,"
                   "identity_hidden_by_buffalo,two_farmers_overlap")
# The 4:3 stage (#14, 2026-12-17): the sim-recipe file fine-tuned at 512x384 (a 640x480
# frame fills the input: no letterbox padding, each object 1.23x the pixels of 416) on two
# fresh pools at 3 frames per episode, read as one; 560 steps of 8 images an epoch (about
# half the pool, drawn afresh each epoch: each image about 3 times over the run).
POOL43_IMAGES, POOL43_SEEDS = 4800, (12, 13)
SIZE43, EPOCHS43, STEPS43, LR43 = "512x384", 6, 560, "5e-4"
HELDOUT4_SEED = 5002
AB_ROWS: dict[str, list[str]] = {
    "sim": ["--recipe", "sim"],
    "paper": ["--recipe", "paper"],
    "sim-single": ["--recipe", "sim", "--assign", "single"],
    "sim-noaug": ["--recipe", "sim", "--no-mosaic", "--no-affine", "--no-hsv"],
}


def _precision() -> str:
    from perception.detector.detector import bf16_supported

    return "bf16" if bf16_supported() else "fp32"


def steps(data: Path) -> dict[str, list[str]]:
    """Step name → the command it runs."""
    pd, pc = str(BIN / "paddysim"), str(BIN / "perception")

    def late_stage(dataset: str, out: str, init: str) -> list[str]:
        """Train on from ``init``'s best epoch at the learning rate training had reached."""
        return [pc, "train", "--data", str(data / dataset), "--config", "yolov3-paddy-lite",
                "--out", str(data / out), "--epochs", str(POLISH_EPOCHS), "--batch-size",
                str(BATCH), "--img-size", str(IMG), "--lr", POLISH_LR, "--init",
                str(data / init / "best.pt"), "--precision", _precision(), "--quiet"]
    def dataset(images: int, out: str, seed: int, frames: int) -> list[str]:
        return [pd, "dataset", "--images", str(images), "--out", str(data / out), "--seed",
                str(seed), "--workers", "2", "--frames-per-episode", str(frames), "--quiet"]

    def evaluate(out: str, heldout: str, *weights: str) -> list[str]:
        return [pc, "evaluate", *[a for w in weights for a in ("--weights", w)], "--data",
                str(data / heldout), "--precision", _precision(), "--json", str(data / out)]

    sim_common = ["--config", "yolov3-paddy-lite", "--split-block", "3", "--batch-size",
                  str(BATCH), "--img-size", str(IMG), "--precision", _precision(), "--init",
                  str(data / "yolov3-paddy-lite-d" / "best.pt"), "--quiet"]
    ab = {}
    for row, flags in AB_ROWS.items():
        ab[f"ab-{row}"] = [pc, "train", "--data", str(data / "ab-data"), "--out",
                           str(data / "ab" / row), "--epochs", "1", "--max-images", "2600",
                           "--val-images", "200", *sim_common, *flags]
        ab[f"ab-{row}-eval"] = evaluate(f"ab/{row}-eval.json", "heldout-3",
                                        str(data / "ab" / row / "best.pt"))
    # the sim row without its weight average: the same run's live weights (last.pt)
    ab["ab-sim-noema-eval"] = evaluate("ab/sim-noema-eval.json", "heldout-3",
                                       str(data / "ab" / "sim" / "last.pt"))
    sim_steps = {
        "data-sim": dataset(SIM_IMAGES, "pool-11", SIM_SEED, 3),
        "heldout-3": dataset(HELDOUT3_IMAGES, "heldout-3", HELDOUT3_SEED, 5),
        "ab-data": dataset(AB_IMAGES, "ab-data", SIM_SEED, 3),
        "ab-shipped-eval": evaluate("ab/shipped-eval.json", "heldout-3",
                                    str(data / "yolov3-paddy-lite-d" / "best.pt")),
        **ab,
        "paddy-lite-sim": [pc, "train", "--data", str(data / "pool-11"), "--out",
                           str(data / "yolov3-paddy-lite-sim"), "--recipe", "sim", "--epochs",
                           str(SIM_EPOCHS), "--val-images", "300", *sim_common],
        "heldout-3-eval": evaluate("heldout-3-eval.json", "heldout-3",
                                   str(data / "yolov3-paddy-lite-d" / "best.pt"),
                                   str(data / "yolov3-paddy-lite-sim" / "best.pt")),
    }
    pools43 = [f"pool-{seed}" for seed in POOL43_SEEDS]
    stage43 = {
        "data-12": dataset(POOL43_IMAGES, pools43[0], POOL43_SEEDS[0], 3),
        "data-13": [*dataset(POOL43_IMAGES, pools43[1], POOL43_SEEDS[1], 3), "--format", "yolo"],
        "paddy-lite-43": [pc, "train", *[a for p in pools43 for a in ("--data", str(data / p))],
                          "--out", str(data / "yolov3-paddy-lite-43"), "--recipe", "sim",
                          "--epochs", str(EPOCHS43), "--max-batches", str(STEPS43),
                          "--val-images", "300", "--config", "yolov3-paddy-lite",
                          "--split-block", "3", "--batch-size", str(BATCH), "--img-size",
                          SIZE43, "--precision", _precision(), "--lr", LR43, "--init",
                          str(data / "yolov3-paddy-lite-sim" / "best.pt"),
                          # the 416 file's anchors × 512/416, as this file was trained
                          "--anchors", "init-scaled", "--quiet"],
        "heldout-3-eval-43": evaluate("heldout-3-eval-43.json", "heldout-3",
                                      str(data / "yolov3-paddy-lite-sim" / "best.pt"),
                                      str(data / "yolov3-paddy-lite-43" / "best.pt")),
        # a second unseen seed: how much a band's AP50 moves from one 300-image set to another
        "heldout-4": [*dataset(HELDOUT3_IMAGES, "heldout-4", HELDOUT4_SEED, 5), "--format", "yolo"],
        "heldout-4-eval-43": evaluate("heldout-4-eval-43.json", "heldout-4",
                                      str(data / "yolov3-paddy-lite-sim" / "best.pt"),
                                      str(data / "yolov3-paddy-lite-43" / "best.pt")),
    }
    sim_steps.update(stage43)
    sim_steps.update(probe_steps(data, pc, pd, _precision()))  # measured, not shipped

    def reid_dataset(images: int, out: str, seed: int) -> list[str]:
        return [*dataset(images, out, seed, 12), "--crops", "--lookalikes"]

    old_enc, new_enc = str(data / "encoder" / "encoder.pt"), \
        str(data / "encoder-lookalike" / "encoder.pt")
    detectors = {"d": str(data / "yolov3-paddy-lite-d" / "best.pt"),
                 "sim": str(data / "yolov3-paddy-lite-sim" / "best.pt")}
    loop = {}
    for tag, weights in detectors.items():
        for what, compare in (("cnn", f"encoder.weights={old_enc},{new_enc}"),
                              ("other", "encoder.kind=histogram,constant")):
            loop[f"encoder-loop-{tag}-{what}"] = [
                pd, "suite", "--scenarios", IDENTITY_SCENES, "--weights", weights,
                "--compare", compare, "--out", str(data / "encoder-loop" / f"{tag}-{what}"),
                "--quiet"]
    reid_steps = {
        "reid-heldout": reid_dataset(REID_HELDOUT_IMAGES, "reid-heldout-5021", REID_HELDOUT_SEED),
        "reid-data": reid_dataset(REID_IMAGES, "reid-train-21", REID_SEED),
        "encoder-lookalike": [pc, "train-encoder", "--crops",
                              str(data / "reid-train-21" / "crops"), "--out",
                              str(data / "encoder-lookalike"), "--init", old_enc, "--sampler",
                              "groups", "--loss", "both", "--epochs", REID_EPOCHS, "--lr",
                              REID_LR, "--threads", "2", "--quiet"],
        "encoder-eval": [pc, "evaluate-encoder", "--crops",
                         str(data / "reid-heldout-5021" / "crops"), "--encoder",
                         f"cnn:{old_enc}", "--encoder", f"cnn:{new_enc}", "--encoder",
                         "histogram", "--encoder", "constant", "--json",
                         str(data / "encoder-eval.json")],
        **loop,
    }
    return {
        "data": [pd, "dataset", "--images", str(TRAIN_IMAGES), "--out", str(data / "train"),
                 "--seed", str(TRAIN_SEED), "--workers", "2", "--crops",
                 "--frames-per-episode", "12", "--quiet"],
        "heldout": dataset(HELDOUT_IMAGES, "heldout", HELDOUT_SEED, 10),
        "anchors": [pc, "anchors", str(data / "train"), "--k", "6"],
        "paddy-lite": [pc, "train", "--data", str(data / "train"), "--config",
                       "yolov3-paddy-lite", "--out", str(data / "yolov3-paddy-lite"),
                       "--epochs", str(EPOCHS), "--batch-size", str(BATCH), "--img-size",
                       str(IMG), "--quiet"],
        "snapshot-e8": [sys.executable, "-c", "import shutil, sys; shutil.copytree(sys.argv[1], "
                        "sys.argv[2], dirs_exist_ok=True)", str(data / "yolov3-paddy-lite"),
                        str(data / "yolov3-paddy-lite-e8")],
        "lite": [pc, "train", "--data", str(data / "train"), "--config", "yolov3-lite",
                 "--out", str(data / "yolov3-lite"), "--epochs", str(EPOCHS), "--batch-size",
                 str(BATCH), "--img-size", str(IMG), "--quiet"],
        "paddy-lite-more": [pc, "train", "--data", str(data / "train"), "--config",
                            "yolov3-paddy-lite", "--out", str(data / "yolov3-paddy-lite"),
                            "--epochs", str(MORE_EPOCHS), "--batch-size", str(BATCH),
                            "--img-size", str(IMG), "--quiet"],
        "data-b": dataset(FINETUNE_IMAGES, "train-b", FINETUNE_SEED, 12),
        "paddy-lite-b": [pc, "train", "--data", str(data / "train-b"), "--config",
                         "yolov3-paddy-lite", "--out", str(data / "yolov3-paddy-lite-b"),
                         "--epochs", str(FINETUNE_EPOCHS), "--batch-size", str(BATCH),
                         "--img-size", str(IMG), "--init",
                         str(data / "yolov3-paddy-lite" / "best.pt"), "--quiet"],
        "paddy-lite-c": late_stage("train-b", "yolov3-paddy-lite-c", "yolov3-paddy-lite-b"),
        "data-c": dataset(THIRD_IMAGES, "train-c", THIRD_SEED, 12),
        "paddy-lite-d": late_stage("train-c", "yolov3-paddy-lite-d", "yolov3-paddy-lite-c"),
        "encoder": [pc, "train-encoder", "--crops", str(data / "train" / "crops"), "--out",
                    str(data / "encoder"), "--epochs", "15", "--threads", "1", "--quiet"],
        "table3": [pc, "evaluate", "--weights", str(data / "yolov3-lite" / "best.pt"),
                   "--weights", str(data / "yolov3-paddy-lite-e8" / "best.pt"), "--data",
                   str(data / "heldout"), "--json", str(data / "table3.json")],
        "heldout-eval": [pc, "evaluate", "--weights",
                         str(data / "yolov3-paddy-lite-d" / "best.pt"),
                         "--data", str(data / "heldout"), "--json",
                         str(data / "heldout-eval.json")],
        "heldout-2": dataset(HELDOUT_IMAGES, "heldout-2", HELDOUT2_SEED, 10),
        "heldout-2-eval": [pc, "evaluate", "--weights",
                           str(data / "yolov3-paddy-lite-b" / "best.pt"), "--weights",
                           str(data / "yolov3-paddy-lite-d" / "best.pt"), "--data",
                           str(data / "heldout-2"), "--json", str(data / "heldout-2-eval.json")],
        **sim_steps,
        **reid_steps,
    }


def run_step(name: str, cmd: list[str], log: dict, data: Path) -> None:
    print(f"[models] {name}: {shlex.join(cmd)}", flush=True)
    t0 = time.time()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.time() - t0
    (data / f"{name}.log").write_text(proc.stdout + proc.stderr)
    if proc.returncode != 0:
        raise SystemExit(f"[models] step {name} failed (exit {proc.returncode}); see "
                         f"{data / (name + '.log')}")
    log_path = data / "models-log.json"  # re-read: another step may run beside this one
    log.update(json.loads(log_path.read_text()) if log_path.exists() else {})
    log[name] = {"command": shlex.join(cmd), "wall_s": round(wall, 1),
                 "stdout_tail": proc.stdout.strip().splitlines()[-12:]}
    log_path.write_text(json.dumps(log, indent=2))


def _relative(log: dict) -> dict:
    """Commands as a reader types them, from the project root (no machine paths)."""
    root = str(Path.cwd()) + "/"
    return {k: {**v, "command": v["command"].replace(root, "")} for k, v in log.items()}


def _card_detector(name: str, data: Path, out: Path, log: dict) -> None:
    from perception.detector.weights import read_weights_file

    stages = [data / name]  # training folders, in order; the last one's best.pt ships
    for suffix in ("-b", "-c", "-d"):
        if name == "yolov3-paddy-lite" and (data / f"{name}{suffix}" / "summary.json").exists():
            stages.append(data / f"{name}{suffix}")
    train_dir = stages[-1]
    summary = json.loads((train_dir / "summary.json").read_text())
    weights = read_weights_file(train_dir / "best.pt")
    shutil.copyfile(train_dir / "best.pt", out / f"{name}.pt")
    shutil.copyfile(train_dir / "loss.png", out / f"{name}-loss.png")
    anchors = weights["anchors"].round().int().tolist()
    table = json.loads((data / "table3.json").read_text()) if (data / "table3.json").exists() \
        else {"results": []}
    own_eval = data / "heldout-eval.json"
    if name == "yolov3-paddy-lite" and own_eval.exists():
        ev, eval_key = json.loads(own_eval.read_text())["results"][0], "heldout-eval"
    else:
        ev = next((r for r in table["results"] if r["config"] == name), None)
        eval_key = "table3"
    key = "paddy-lite" if name == "yolov3-paddy-lite" else "lite"
    # the epochs' own times (a resumed training's log only covers its last part)
    rows = []
    for stage in stages:
        with open(stage / "history.csv") as fh:
            rows += list(csv.DictReader(fh))
    train_min = sum(float(r["seconds"]) for r in rows) / 60
    fine_tuned = len(stages) > 1 and "paddy-lite-b" in log
    polished = len(stages) > 2 and "paddy-lite-c" in log
    third = len(stages) > 3 and "paddy-lite-d" in log
    lines = [
        f"# Model card: `{name}.pt`", "",
        f"- **Network**: `{name}` ({'improved, 2 scales (13, 26)' if 'paddy' in name else 'standard, 3 scales (13, 26, 52)'}), input {summary['img_size']} px, classes person, water_buffalo.",
        f"- **Data**: `{log['data']['command']}` (seed {TRAIN_SEED}); the trainer's seeded 65 % / 35 % split.",
        f"- **Recipe**: `{log[key]['command']}` — flips, Adam 1e-3, LR halved after 2 epochs without validation improvement, early stop after 3, best epoch kept; batch {BATCH} (the paper used 2; on 2 CPU cores 8 is as fast per image and steadier).",
        *([f"- **Trained on** from the epoch-{EPOCHS} snapshot (kept for Table 3): "
           f"`{log['paddy-lite-more']['command']}`"] if name == "yolov3-paddy-lite"
          and "paddy-lite-more" in log else []),
        *([f"- **Fine-tuned** from that run's best epoch on a second, larger dataset "
           f"(`{log['data-b']['command']}`, seed {FINETUNE_SEED}; the first run's validation "
           f"loss had levelled off): `{log['paddy-lite-b']['command']}`. It keeps the first "
           "run's anchors."] if fine_tuned else []),
        *([f"- **Trained on** from that fine-tuning's best epoch (its validation loss was "
           f"still falling when its {FINETUNE_EPOCHS} epochs ran out), at the learning rate "
           f"it had reached: `{log['paddy-lite-c']['command']}`."] if polished else []),
        *([f"- **Fine-tuned** again from that run's best epoch, on a third dataset of new "
           f"scenes (`{log['data-c']['command']}`, seed {THIRD_SEED}; the previous stage "
           f"over-fitted: its training loss kept falling, its validation loss did not): "
           f"`{log['paddy-lite-d']['command']}`. This is the shipped file."] if third else []),
        f"- **Anchors** (k-means, 1 − IoU, px at {summary['img_size']}): {anchors}",
        f"- **Epochs run**: {len(rows)} in all"
        + (f" ({summary['epochs_run']} in the last stage, best epoch {summary['best_epoch']} "
           f"of it" if fine_tuned else f" (best epoch {summary['best_epoch']}")
        + f", stopped early: {summary['stopped_early']}; {'the last stage ' if fine_tuned else ''}"
        f"in {summary.get('precision', 'fp32')}); training time {train_min:.1f} min on 2 CPU cores (shared with other work at times).",
        f"- **Best validation loss**: {summary['best_val_loss']:.3f}; per scale: "
        + ", ".join(f"{k} {v:.3f}" for k, v in summary["best_val_per_scale"].items()),
        f"- **Loss curve**: `{name}-loss.png`", "",
    ]
    if ev:
        pc = ev["per_class"]
        lines += [
            f"## Held-out figures ({ev['images']} images, `{log['heldout']['command']}`)", "",
            f"Measured with `{log[eval_key]['command']}`:", "",
            "| | strict mIoU | matched mIoU | AP50 | precision | recall |",
            "|---|---|---|---|---|---|",
            f"| all | {ev['mIoU']:.3f} | {ev['mIoU_matched']:.3f} | {ev['AP50']:.3f} | {ev['precision']:.3f} | {ev['recall']:.3f} |",
        ]
        for cls in ("person", "water_buffalo"):
            c = pc[cls]
            lines.append(f"| {cls} | {c['mIoU']:.3f} | {c['mIoU_matched']:.3f} | {c['AP50']:.3f} | {c['precision']:.3f} | {c['recall']:.3f} |")
        lines += ["", f"Median {ev['ms_per_image']} ms per 640x480 image ({ev['fps']} FPS, 2 threads, including letterbox and NMS; the machine was shared).", ""]
    second = data / "heldout-2-eval.json"
    if name == "yolov3-paddy-lite" and second.exists() and "heldout-2-eval" in log:
        lines += heldout2_lines(json.loads(second.read_text())["results"], log)
    if len(table["results"]) == 2:
        lines += table3_lines(table, log)
    lines += ["Remake: `make models` (runs `python -m paddysim.models`).", ""]
    (out / f"{name}.md").write_text("\n".join(lines))


def heldout2_lines(results: list[dict], log: dict) -> list[str]:
    """The second held-out set: the previous shipped file beside this one."""
    lines = [f"## Second held-out set ({results[0]['images']} images, rendered by the current "
             f"renderer: `{log['heldout-2']['command']}`)", "",
             f"`{log['heldout-2-eval']['command']}`:", "",
             "| weights | strict mIoU | matched mIoU | AP50 | AP50 person | AP50 buffalo |",
             "|---|---|---|---|---|---|"]
    for r in results:
        pc = r["per_class"]
        lines.append(f"| `{Path(r['weights']).parent.name}/best.pt` | {r['mIoU']:.3f} | "
                     f"{r['mIoU_matched']:.3f} | {r['AP50']:.3f} | {pc['person']['AP50']:.3f} | "
                     f"{pc['water_buffalo']['AP50']:.3f} |")
    return lines + [""]


def table3_lines(table: dict, log: dict) -> list[str]:
    """The paper's Table 3 in simulation: both lite detectors after the same 8 epochs."""
    lines = ["## Table 3 in simulation (standard vs improved, equal width and training)", "",
             f"`{log['table3']['command']}`", "",
             "| | strict mIoU | matched mIoU | AP50 | FPS |", "|---|---|---|---|---|"]
    for r in table["results"]:
        lines.append(f"| {r['config']} | {r['mIoU']:.3f} | {r['mIoU_matched']:.3f} | "
                     f"{r['AP50']:.3f} | {r['fps']} |")
    lines += ["", f"Speed ratio improved / standard: {table['speed_ratio_second_over_first']}; "
              f"mIoU improved − standard: {table['mIoU_difference_second_minus_first']:+.4f}.",
              ""]
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m paddysim.models", description=__doc__)
    ap.add_argument("--data", default="data")
    ap.add_argument("--out", default="assets/models")
    ap.add_argument("--step", action="append", default=None,
                    help="run only these steps (default: all, in order)")
    ap.add_argument("--cards-only", action="store_true")
    args = ap.parse_args(argv)
    data, out = Path(args.data), Path(args.out)
    data.mkdir(parents=True, exist_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    log_path = data / "models-log.json"
    log = json.loads(log_path.read_text()) if log_path.exists() else {}
    if not args.cards_only:
        for name, cmd in steps(data).items():
            if args.step is None or name in args.step:
                run_step(name, cmd, log, data)
    log = _relative(log)
    for name in ("yolov3-paddy-lite", "yolov3-lite"):
        if (data / name / "summary.json").exists():
            _card_detector(name, data, out, log)
    if (data / "yolov3-paddy-lite-sim" / "summary.json").exists() and "paddy-lite-sim" in log:
        write_sim_card(data, out, log, SIM_IMAGES)
    if "paddy-lite-43" in log:  # the 4:3 stage ships over the 416 px file
        write_43_card(data, out, log)
    if (data / "encoder-lookalike" / "metrics.json").exists() and "encoder-lookalike" in log:
        write_encoder_card(data, out, log)
    elif (data / "encoder" / "metrics.json").exists():
        write_first_encoder_card(data, out, log)
    return 0


if __name__ == "__main__":
    sys.exit(main())
