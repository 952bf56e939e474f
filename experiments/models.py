"""Remake what ships in ``assets/models/`` from scratch (``make models``): generate the
data, train the improved and the standard lite detectors and the appearance encoder,
measure them on held-out data, copy the shipped files and write their model cards; then
refit the perception error model v2 on closed-loop runs of the stack just made (it must be
refitted whenever the detector or the tracker changes) and validate it per variable and
per policy (``assets/pem/``).

``python -m experiments.models [--data data] [--out assets/models] [--step NAME]…
[--cards-only] [--list]``

Every step is a project command (recorded verbatim in ``data/models-log.json`` and in the
cards) and is resumable: the dataset generator and the trainer pick up where a killed run
stopped. ``SHIPPED`` below is the one place that decides which file ships; the lab's
steps (``python -m experiments.lab``) write only under ``data/``.
"""

from __future__ import annotations

import argparse
import json
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

BIN = Path(sys.executable).parent
TRAIN_IMAGES, HELDOUT_IMAGES = 2400, 400
TRAIN_SEED, HELDOUT_SEED = 1, 1001
EPOCHS, BATCH, IMG = 8, 8, 416  # both detectors: the Table 3 comparison at equal training
MORE_EPOCHS = 16  # the improved model trains on from epoch 8 to here
# then fine-tuned on a second, larger dataset, trained on at the learning rate it had
# reached (bfloat16 where the CPU has it), and fine-tuned on a third dataset of new scenes
FINETUNE_IMAGES, FINETUNE_SEED, FINETUNE_EPOCHS = 4800, 2, 14
POLISH_EPOCHS, POLISH_LR = 14, "2.5e-4"
THIRD_IMAGES, THIRD_SEED = 4800, 3
# the sim recipe (perception train --recipe sim) from the -d file, on a pool of fresh
# scenes at 3 frames per episode; a held-out set of unseen scenes at 5 frames per episode
SIM_IMAGES, SIM_SEED, SIM_EPOCHS = 5313, 11, 11
HELDOUT3_IMAGES, HELDOUT3_SEED = 300, 5001
# the 4:3 stage: the sim-recipe file fine-tuned at 512x384 on two fresh pools read as
# one, 560 steps of 8 images an epoch drawn afresh; a second unseen held-out seed
POOL43_IMAGES, POOL43_SEEDS = 4800, (12, 13)
SIZE43, EPOCHS43, STEPS43, LR43 = "512x384", 6, 560, "5e-4"
HELDOUT4_SEED = 5002
# int8: static quantization of the shipped weights, calibrated on frames of unseen scenes
CALIB_IMAGES, CALIB_SEED, CALIB_USED = 200, 41, 200
# the look-alike appearance encoder: fine-tuned from the `encoder` step's file on crops of
# look-alike scenes, scored on look-alike scenes of an unseen seed and in the closed loop
REID_IMAGES, REID_SEED = 2400, 21
REID_HELDOUT_IMAGES, REID_HELDOUT_SEED = 720, 5021
REID_EPOCHS, REID_LR = "10", "3e-4"
# the fast encoder: widths 16, 32, 64 behind a stride-2 stem (a sixteenth of the work),
# trained on the same look-alike crops with the look-alike file as its teacher
SMALL_WIDTHS, SMALL_EPOCHS, SMALL_LR = "16,32,64", "12", "1e-3"
IDENTITY_SCENES = ("identity_crew_row,identity_herd,identity_cross_return,"
                   "identity_hidden_by_buffalo,two_farmers_overlap")
# the perception error model v2: 120-frame closed-loop runs of these scenes with the stack
# made above, seed 11 to fit and seed 21 held out; the renderer's geometry from five of
# them; per policy, these policies on the env's default scenes, 20 episodes from seed 0
PEM_SCENES = ("head_on_approach", "crossing_farmer", "buffalo_crossing", "far_field",
              "farmer_leading_buffalo", "farmer_postures", "two_farmers_overlap",
              "identity_hidden_by_buffalo")
PEM_FIT_SEED, PEM_HELDOUT_SEED, PEM_FRAMES = 11, 21, 120
# more fits of the head-on approach, whose few frames at 1.5-4 m from the machine would
# otherwise leave the near range's box-bias cells under their minimum of samples (seeds
# outside the policy validation's 0-19 and the held-out runs' 21)
PEM_NEAR_SCENE, PEM_NEAR_SEEDS = "head_on_approach", (31, 32, 33, 34, 35, 36, 37, 38)
# and near-range fit scenes (experiments/pem_scenes/near-*.yaml, at their own seeds): a
# farmer or a buffalo walking into a slow or stopped machine, for the last two metres
_REPO = Path(__file__).resolve().parents[1]
PEM_CUT_SCENES = tuple(sorted(str(p.relative_to(_REPO)) for p in
                              (_REPO / "experiments" / "pem_scenes").glob("near-*.yaml")))
PEM_GEOMETRY_SCENES = ("head_on_approach,two_farmers_overlap,identity_hidden_by_buffalo,"
                       "farmer_leading_buffalo,crossing_farmer")
PEM_POLICIES = ("always_go,stop_if_in_path,slow_down_by_ttc,stop_until_clear,"
                "assets/policies/ppo-bc/policy.zip,assets/policies/ppo-bc/policy-150k.zip,"
                "assets/policies/ppo-memory/policy.zip,assets/policies/ppo-bc-v2/policy-25k.zip,"
                "assets/policies/ppo-bc-v2/policy.zip")
PEM_EPISODES = 20

# The one place that decides what ships: file in the models folder → (the step that
# makes it, its source under the data folder).
SHIPPED: dict[str, tuple[str, str]] = {
    "yolov3-paddy-lite.pt": ("paddy-lite-43", "yolov3-paddy-lite-43/best.pt"),
    "yolov3-paddy-lite-loss.png": ("paddy-lite-43", "yolov3-paddy-lite-43/loss.png"),
    "yolov3-lite.pt": ("lite", "yolov3-lite/best.pt"),
    "yolov3-lite-loss.png": ("lite", "yolov3-lite/loss.png"),
    "encoder.pt": ("encoder-lookalike", "encoder-lookalike/encoder.pt"),
    "encoder-small.pt": ("encoder-small", "encoder-small/encoder.pt"),
    "yolov3-paddy-lite-int8.onnx": ("int8-43", "yolov3-paddy-lite-43/best-int8.onnx"),
}
# The same for the error model's files, which ship in assets/pem/ (beside --out).
SHIPPED_PEM: dict[str, tuple[str, str]] = {
    "pem-v2.json": ("pem-fit", "pem/pem-v2.json"),
    "validation-v2-variables.json": ("pem-validate-variables", "pem/validation-v2-variables.json"),
    "validation-v2-policies.json": ("pem-validate-policies", "pem/validation-v2-policies.json"),
}


def precision() -> str:
    """``bf16`` where the CPU has native bfloat16, else ``fp32``."""
    from perception.detector.detector import bf16_supported

    return "bf16" if bf16_supported() else "fp32"


def dataset_cmd(data: Path, images: int, out: str, seed: int, frames: int) -> list[str]:
    """``paddysim dataset`` of ``images`` images of seed ``seed`` into ``data/out``."""
    return [str(BIN / "paddysim"), "dataset", "--images", str(images), "--out",
            str(data / out), "--seed", str(seed), "--workers", "2", "--frames-per-episode",
            str(frames), "--quiet"]


def evaluate_cmd(data: Path, out: str, heldout: str, *weights: str) -> list[str]:
    """``perception evaluate`` of ``weights`` on ``data/heldout`` into ``data/out``."""
    return [str(BIN / "perception"), "evaluate",
            *[a for w in weights for a in ("--weights", w)], "--data", str(data / heldout),
            "--precision", precision(), "--json", str(data / out)]


def steps(data: Path) -> dict[str, list[str]]:
    """Step name → the command it runs, in order: every step the shipped files and the
    figures of their cards need, and nothing else."""
    pd, pc = str(BIN / "paddysim"), str(BIN / "perception")

    def late_stage(dataset: str, out: str, init: str) -> list[str]:
        """Train on from ``init``'s best epoch at the learning rate training had reached."""
        return [pc, "train", "--data", str(data / dataset), "--config", "yolov3-paddy-lite",
                "--out", str(data / out), "--epochs", str(POLISH_EPOCHS), "--batch-size",
                str(BATCH), "--img-size", str(IMG), "--lr", POLISH_LR, "--init",
                str(data / init / "best.pt"), "--precision", precision(), "--quiet"]

    def paddy_train(dataset: str, out: str, epochs: int, *extra: str) -> list[str]:
        return [pc, "train", "--data", str(data / dataset), "--config", "yolov3-paddy-lite",
                "--out", str(data / out), "--epochs", str(epochs), "--batch-size", str(BATCH),
                "--img-size", str(IMG), *extra, "--quiet"]

    sim43, sim = str(data / "yolov3-paddy-lite-43" / "best.pt"), \
        str(data / "yolov3-paddy-lite-sim" / "best.pt")
    pools43 = [f"pool-{seed}" for seed in POOL43_SEEDS]
    old_enc, new_enc = str(data / "encoder" / "encoder.pt"), \
        str(data / "encoder-lookalike" / "encoder.pt")
    detectors = {"d": str(data / "yolov3-paddy-lite-d" / "best.pt"), "sim": sim}
    loop = {}
    for tag, weights in detectors.items():
        for what, compare in (("cnn", f"encoder.weights={old_enc},{new_enc}"),
                              ("other", "encoder.kind=histogram,constant")):
            loop[f"encoder-loop-{tag}-{what}"] = [
                pd, "suite", "--scenarios", IDENTITY_SCENES, "--weights", weights,
                "--compare", compare, "--out", str(data / "encoder-loop" / f"{tag}-{what}"),
                "--quiet"]

    def reid_dataset(images: int, out: str, seed: int) -> list[str]:
        return [*dataset_cmd(data, images, out, seed, 12), "--crops", "--lookalikes"]

    # the shipped stack: the 4:3 file (int8 beside it, step int8-43) and encoder-small
    pem = pem_steps(data, sim43, str(data / "encoder-small" / "encoder.pt"))

    return {
        # the data and the two detectors of Table 3 (8 epochs each)
        "data": [pd, "dataset", "--images", str(TRAIN_IMAGES), "--out", str(data / "train"),
                 "--seed", str(TRAIN_SEED), "--workers", "2", "--crops",
                 "--frames-per-episode", "12", "--quiet"],
        "heldout": dataset_cmd(data, HELDOUT_IMAGES, "heldout", HELDOUT_SEED, 10),
        "anchors": [pc, "anchors", str(data / "train"), "--k", "6"],
        "paddy-lite": paddy_train("train", "yolov3-paddy-lite", EPOCHS),
        "snapshot-e8": [sys.executable, "-c", "import shutil, sys; shutil.copytree(sys.argv[1], "
                        "sys.argv[2], dirs_exist_ok=True)", str(data / "yolov3-paddy-lite"),
                        str(data / "yolov3-paddy-lite-e8")],
        "lite": [pc, "train", "--data", str(data / "train"), "--config", "yolov3-lite",
                 "--out", str(data / "yolov3-lite"), "--epochs", str(EPOCHS), "--batch-size",
                 str(BATCH), "--img-size", str(IMG), "--quiet"],
        "table3": [pc, "evaluate", "--weights", str(data / "yolov3-lite" / "best.pt"),
                   "--weights", str(data / "yolov3-paddy-lite-e8" / "best.pt"), "--data",
                   str(data / "heldout"), "--json", str(data / "table3.json")],
        # the improved detector's chain at 416 px
        "paddy-lite-more": paddy_train("train", "yolov3-paddy-lite", MORE_EPOCHS),
        "data-b": dataset_cmd(data, FINETUNE_IMAGES, "train-b", FINETUNE_SEED, 12),
        "paddy-lite-b": paddy_train("train-b", "yolov3-paddy-lite-b", FINETUNE_EPOCHS,
                                    "--init", str(data / "yolov3-paddy-lite" / "best.pt")),
        "paddy-lite-c": late_stage("train-b", "yolov3-paddy-lite-c", "yolov3-paddy-lite-b"),
        "data-c": dataset_cmd(data, THIRD_IMAGES, "train-c", THIRD_SEED, 12),
        "paddy-lite-d": late_stage("train-c", "yolov3-paddy-lite-d", "yolov3-paddy-lite-c"),
        "data-sim": dataset_cmd(data, SIM_IMAGES, "pool-11", SIM_SEED, 3),
        "paddy-lite-sim": [pc, "train", "--data", str(data / "pool-11"), "--out",
                           str(data / "yolov3-paddy-lite-sim"), "--recipe", "sim", "--epochs",
                           str(SIM_EPOCHS), "--val-images", "300", "--config",
                           "yolov3-paddy-lite", "--split-block", "3", "--batch-size",
                           str(BATCH), "--img-size", str(IMG), "--precision", precision(),
                           "--init", str(data / "yolov3-paddy-lite-d" / "best.pt"), "--quiet"],
        # the shipped stage: 4:3 input, and its held-out figures on two unseen seeds
        "data-12": dataset_cmd(data, POOL43_IMAGES, pools43[0], POOL43_SEEDS[0], 3),
        "data-13": [*dataset_cmd(data, POOL43_IMAGES, pools43[1], POOL43_SEEDS[1], 3),
                    "--format", "yolo"],
        "paddy-lite-43": [pc, "train", *[a for p in pools43 for a in ("--data", str(data / p))],
                          "--out", str(data / "yolov3-paddy-lite-43"), "--recipe", "sim",
                          "--epochs", str(EPOCHS43), "--max-batches", str(STEPS43),
                          "--val-images", "300", "--config", "yolov3-paddy-lite",
                          "--split-block", "3", "--batch-size", str(BATCH), "--img-size",
                          SIZE43, "--precision", precision(), "--lr", LR43, "--init", sim,
                          # the 416 file's anchors × 512/416, as this file was trained
                          "--anchors", "init-scaled", "--quiet"],
        "heldout-3": dataset_cmd(data, HELDOUT3_IMAGES, "heldout-3", HELDOUT3_SEED, 5),
        "heldout-4": [*dataset_cmd(data, HELDOUT3_IMAGES, "heldout-4", HELDOUT4_SEED, 5),
                      "--format", "yolo"],
        "heldout-3-eval-43": evaluate_cmd(data, "heldout-3-eval-43.json", "heldout-3", sim,
                                          sim43),
        "heldout-4-eval-43": evaluate_cmd(data, "heldout-4-eval-43.json", "heldout-4", sim,
                                          sim43),
        # int8 of the shipped file (detector.precision int8), and its held-out cost
        "calib-41": [*dataset_cmd(data, CALIB_IMAGES, "calib-41", CALIB_SEED, 5),
                     "--format", "yolo"],
        "int8-43": [pc, "export", "onnx", "--weights", sim43, "--out",
                    str(data / "yolov3-paddy-lite-43" / "best-int8.onnx"), "--int8",
                    "--calibrate", str(data / "calib-41"), "--calibration-images",
                    str(CALIB_USED)],
        **{f"heldout-{n}-eval-{precision}-ort": [
            pc, "evaluate", "--weights", sim43, "--data", str(data / f"heldout-{n}"),
            "--precision", precision, "--runtime", "onnxruntime", "--json",
            str(data / f"heldout-{n}-eval-{precision}-ort.json")]
           for n in (3, 4) for precision in ("fp32", "int8")},
        # the appearance encoder: the first file, then the look-alike fine-tuning
        "encoder": [pc, "train-encoder", "--crops", str(data / "train" / "crops"), "--out",
                    str(data / "encoder"), "--epochs", "15", "--threads", "1", "--quiet"],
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
        "encoder-small": [pc, "train-encoder", "--crops", str(data / "reid-train-21" / "crops"),
                          "--out", str(data / "encoder-small"), "--teacher", new_enc,
                          "--loss", "both", "--widths", SMALL_WIDTHS, "--stem-stride", "2",
                          "--sampler", "groups", "--epochs", SMALL_EPOCHS, "--lr", SMALL_LR,
                          "--threads", "2", "--quiet"],
        "encoder-small-eval": [pc, "evaluate-encoder", "--crops",
                               str(data / "reid-heldout-5021" / "crops"), "--encoder",
                               f"cnn:{new_enc}", "--encoder",
                               f"cnn:{data / 'encoder-small' / 'encoder.pt'}", "--json",
                               str(data / "encoder-small-eval.json")],
        **loop,
        **pem,
    }


def pem_run_dir(data: Path, scene: str, seed: int) -> Path:
    """The closed-loop run folder of ``scene`` at ``seed`` the error model's steps use."""
    fit = seed == PEM_FIT_SEED or seed in PEM_NEAR_SEEDS
    return data / "pem" / ("fit" if fit else "heldout") / f"{scene}-s{seed}"


def pem_steps(data: Path, weights: str, encoder: str) -> dict[str, list[str]]:
    """The error model's steps: the runs (the detector ``weights`` and ``encoder`` made
    above), the renderer's geometry, the fit, and both validations on what the fit never
    saw (held-out runs; held-out family seeds)."""
    pd = str(BIN / "paddysim")
    runs = {}

    def run(scene: str, seed: int | None, out: Path | None = None) -> list[str]:
        """``paddysim run`` of ``scene`` at ``seed`` (None: the scene file's own)."""
        seeded = [] if seed is None else ["--seed", str(seed)]
        return [pd, "run", "scenario", scene, *seeded, "--frames", str(PEM_FRAMES),
                "--no-video", "--quiet", "--weights", weights, "--set",
                f"encoder.weights={encoder}", "--overwrite", "--out",
                str(out or pem_run_dir(data, scene, seed))]

    for seed in (PEM_FIT_SEED, PEM_HELDOUT_SEED):
        for scene in PEM_SCENES:
            kind = "fit" if seed == PEM_FIT_SEED else "heldout"
            runs[f"pem-run-{kind}-{scene}"] = run(scene, seed)
    fit_dirs = [str(pem_run_dir(data, s, PEM_FIT_SEED)) for s in PEM_SCENES]
    for seed in PEM_NEAR_SEEDS:
        runs[f"pem-run-fit-{PEM_NEAR_SCENE}-s{seed}"] = run(PEM_NEAR_SCENE, seed)
        fit_dirs.append(str(pem_run_dir(data, PEM_NEAR_SCENE, seed)))
    for path in PEM_CUT_SCENES:
        name = Path(path).stem
        runs[f"pem-run-fit-{name}"] = run(path, None, data / "pem" / "fit" / name)
        fit_dirs.append(str(data / "pem" / "fit" / name))
    model = str(data / "pem" / "pem-v2.json")
    geometry = str(data / "pem" / "geometry.json")
    held = [str(pem_run_dir(data, s, PEM_HELDOUT_SEED)) for s in PEM_SCENES]
    return {
        **runs,
        "pem-geometry": [pd, "pem", "visibility-check", "--scenarios", PEM_GEOMETRY_SCENES,
                         "--seed", "0", "--steps", "150", "--json", geometry],
        "pem-fit": [pd, "pem", "fit", *fit_dirs, "--geometry", geometry, "--out", model],
        "pem-validate-variables": [pd, "pem", "validate", "--per-variable", *held, "--model",
                                   model, "--json",
                                   str(data / "pem" / "validation-v2-variables.json")],
        # resumable: a killed run goes on from the JSON (about 2 h of real tracks on 2 cores)
        "pem-validate-policies": [pd, "pem", "validate", "--policies", PEM_POLICIES,
                                  "--episodes", str(PEM_EPISODES), "--model", model,
                                  "--set", f"perception.detector.weights={weights}",
                                  "--set", f"perception.encoder.weights={encoder}",
                                  "--workers", "2", "--quiet", "--json",
                                  str(data / "pem" / "validation-v2-policies.json")],
    }


def run_step(name: str, cmd: list[str], log: dict, data: Path) -> None:
    """Run one step, keep its output in ``data/NAME.log`` and its command, wall time (s)
    and last lines in ``data/models-log.json``; exit when it fails."""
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


def relative(log: dict) -> dict:
    """Commands as a reader types them, from the project root (no machine paths)."""
    root = str(Path.cwd()) + "/"
    return {k: {**v, "command": v["command"].replace(root, "")} for k, v in log.items()}


def ship(data: Path, out: Path, log: dict) -> list[str]:
    """Copy each ``SHIPPED`` file whose step has run from ``data`` into ``out`` (and each
    ``SHIPPED_PEM`` file into ``out``'s sibling ``pem``); the names copied. The only code
    that writes a shipped weights or error-model file."""
    copied = []
    for table, folder in ((SHIPPED, out), (SHIPPED_PEM, out.parent / "pem")):
        for name, (step, source) in table.items():
            if step in log and (data / source).exists():
                folder.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(data / source, folder / name)
                copied.append(name)
    return copied


def write_cards(data: Path, out: Path, log: dict) -> list[str]:
    """Write the card of each shipped model whose figures are in ``data``; the names."""
    from experiments.detector_card import write_lite_card
    from experiments.encoder_card import write_encoder_card
    from experiments.sim43_card import write_43_card

    written = []
    if write_lite_card(data, out, log):
        written.append("yolov3-lite.md")
    if write_43_card(data, out, log):
        written.append("yolov3-paddy-lite.md")
    if write_encoder_card(data, out, log):
        written.append("encoder.md")
    return written


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m experiments.models", description=__doc__)
    ap.add_argument("--data", default="data")
    ap.add_argument("--out", default="assets/models")
    ap.add_argument("--step", action="append", default=None,
                    help="run only these steps (default: all, in order)")
    ap.add_argument("--cards-only", action="store_true",
                    help="run no step: copy the shipped files and write the cards")
    ap.add_argument("--list", action="store_true", help="print the steps and what ships")
    args = ap.parse_args(argv)
    data, out = Path(args.data), Path(args.out)
    chain = steps(data)
    if args.list:
        for name, cmd in chain.items():
            print(f"{name}: {shlex.join(cmd)}")
        for name, (step, source) in SHIPPED.items():
            print(f"ships {name} <- {data / source} (step {step})")
        return 0
    unknown = sorted(set(args.step or ()) - set(chain))
    if unknown:
        raise SystemExit(f"[models] unknown step(s) {unknown}: `make models` has "
                         f"{list(chain)}; the lab's steps run with python -m experiments.lab")
    data.mkdir(parents=True, exist_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    log_path = data / "models-log.json"
    log = json.loads(log_path.read_text()) if log_path.exists() else {}
    if not args.cards_only:
        for name, cmd in chain.items():
            if args.step is None or name in args.step:
                run_step(name, cmd, log, data)
    log = relative(log)
    shipped = ship(data, out, log)
    cards = write_cards(data, out, log)
    print(f"[models] shipped {shipped or 'nothing'}; cards {cards or 'none'}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
