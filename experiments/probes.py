"""Probe steps of the lab (``python -m experiments.lab --step NAME``) that measure the
shipped detector without replacing it: the capacity A/B, Table 3 under the sim recipe,
where the misses are, and the rest below. Every output lies under the data folder; their
figures are in the card's notes (``assets/models/notes/sim43.md``).

- ``cap-narrow`` / ``cap-wide``: two more epochs of the sim recipe from the 4:3 file
  on the same two pools, once at its own width and once as ``yolov3-paddy-lite-wide``
  (×1.5 channels at strides 16/32 and the head, started computing the same function).
  Same steps, schedule and data: the only difference is the capacity.
- ``t3-improved`` / ``t3-standard``: the paper's Table 3 with the sim recipe. Both heads
  start fresh on the 4:3 file's backbone (``--init-parts backbone``, k-means anchors)
  and train one epoch of the same 560 steps.
- ``misses``: ``paddysim detector-misses`` of the 4:3 file on both held-out sets.
- ``size-512`` / ``size-640``: the 4:3 file scored at its own 512×384 input and, with
  no training, at 640×480 (the anchors stay in input pixels).
- ``res-640``: the ``cap-narrow`` run at a 640×480 input (its control: same start, data,
  steps and schedule; only ``--img-size`` differs); ``res-eval`` scores it at 640×480.
- ``size-loop``: the ci suite with the 4:3 file at both inputs (onnxruntime).
- ``objpos-4`` / ``objpos-eval``: the ``cap-narrow`` run with ``--obj-pos-weight 4`` (its
  only difference), scored against its start and its control; ``objpos-loop``: the closed
  loop of every gated scene with its start and with it.
- ``objpos-thresholds``: the tracker's ``min_confidence`` swept over replays of
  ``objpos-loop`` (the scenes' own seeds, where it was tuned); ``objpos-seeds`` records
  the same scenes at two other seeds with both files, and ``objpos-seeds-thresholds``
  sweeps the same values there (the check on seeds the tuning never saw).
- ``fit-600-data`` / ``fit-600`` / ``fit-600-eval``: how much of 600 images (200 scenes)
  the 4:3 file can fit: flips only, no weight average, 600 steps; scored on 300 of its own
  training images and on the held-out sets. ``fit-3000-*``: the same at
  5× the images and the same views per image (3,000 images of seed 32, 3,000 steps): the
  test between too little variety and an irreducible scatter.
- ``pool-14`` / ``box-ctl`` / ``box-4x`` / ``box-eval``: one epoch (560 steps) of the sim
  recipe from the 4:3 file on a fresh 2,400-image pool, with the box term at its weight
  0.05 and at 0.2 (``--box-weight``, the only difference), scored on the held-out sets.
- ``ab43-ROW`` / ``ab43-eval``: the lever table again at the 4:3 file: the ``box-ctl`` run
  with one sim switch turned back each (``giou``, ``objone``, ``single``, ``flips``,
  ``noema``, ``plateau``) or one lever added (``multiscale``), the same 262 steps from the same start, scored on the held-out
  sets beside the control.
- ``label-audit-5001`` / ``label-audit-5002``: ``paddysim label-audit`` of the 4:3 file on
  the held-out sets' images (the labels against their actors' pixels without fragments
  and thin parts, and the file's fit to each).
"""

from __future__ import annotations

from pathlib import Path

POOLS = ("pool-12", "pool-13")
HELDOUTS = ("heldout-3", "heldout-4")
SIZE, STEPS, BATCH = "512x384", "560", "8"
CAP_EPOCHS, CAP_LR = "2", "3e-4"
GATED_SCENES = ("buffalo_crossing", "crossing_farmer", "empty_field", "farmer_leading_buffalo",
                "head_on_approach", "identity_crew_row", "identity_cross_return",
                "identity_herd", "identity_hidden_by_buffalo", "two_farmers_overlap",
                "far_field", "farmer_postures")
T3_EPOCHS, T3_LR = "1", "1e-3"
THRESHOLDS = "tracker.min_confidence=0.3,0.4,0.5,0.6,0.7"
CHECK_SEEDS = "101,102"  # seeds no scenario ships with
AB43_ROWS = {"giou": ("--box-loss", "giou"), "objone": ("--obj-target", "one"),
             "single": ("--assign", "single"), "flips": ("--no-mosaic", "--no-affine", "--no-hsv"),
             "noema": ("--no-ema",), "plateau": ("--schedule", "plateau"),
             "multiscale": ("--multi-scale",)}


def probe_steps(data: Path, pc: str, pd: str, precision: str) -> dict[str, list[str]]:
    """Step name → command; ``pc`` / ``pd`` are the perception / paddysim executables."""
    file43 = str(data / "yolov3-paddy-lite-43" / "best.pt")
    pools = [a for p in POOLS for a in ("--data", str(data / p))]
    heldouts = [a for h in HELDOUTS for a in ("--data", str(data / h))]

    def train(config: str, out: str, epochs: str, lr: str, *extra: str, size: str = SIZE
              ) -> list[str]:
        return [pc, "train", *pools, "--out", str(data / out), "--recipe", "sim", "--epochs",
                epochs, "--steps-per-epoch", STEPS, "--val-images", "300", "--config", config,
                "--split-block", "3", "--batch-size", BATCH, "--img-size", size,
                "--precision", precision, "--lr", lr, "--init", file43, *extra, "--quiet"]

    def fit_steps(name: str, images: str, seed: str) -> dict[str, list[str]]:
        """Data, training (flips only, no average, 8 views of each image) and scores of a
        repetition probe over ``images`` fresh images."""
        run = data / f"{name}-run"
        return {
            f"{name}-data": [pd, "dataset", "--images", images, "--out", str(data / name),
                             "--seed", seed, "--workers", "2", "--frames-per-episode", "3",
                             "--quiet"],
            name: [pc, "train", "--data", str(data / name), "--out", str(run), "--recipe",
                   "sim", "--epochs", "8", "--val-images", "1", "--config",
                   "yolov3-paddy-lite", "--split-block", "3", "--batch-size", BATCH,
                   "--img-size", SIZE, "--precision", precision, "--lr", CAP_LR, "--init",
                   file43, "--no-mosaic", "--no-affine", "--no-hsv", "--no-ema", "--quiet"],
            f"{name}-heldout": evaluate(f"{name}-eval-heldout.json", str(run / "last.pt")),
        }

    def box_ab(out: str, *extra: str) -> list[str]:
        """One epoch on the fresh pool-14 (box-weight A/B)."""
        return [pc, "train", "--data", str(data / "pool-14"), "--out", str(data / out),
                "--recipe", "sim", "--epochs", "1", "--steps-per-epoch", STEPS,
                "--val-images", "300", "--config", "yolov3-paddy-lite", "--split-block", "3",
                "--batch-size", BATCH, "--img-size", SIZE, "--precision", precision, "--lr",
                CAP_LR, "--init", file43, *extra, "--quiet"]

    def evaluate(out: str, *weights: str, size: tuple[str, ...] = ()) -> list[str]:
        return [pc, "evaluate", *[a for w in weights for a in ("--weights", w)], *heldouts,
                "--precision", precision, *size, "--json", str(data / out)]

    return {
        "cap-narrow": train("yolov3-paddy-lite", "cap-narrow", CAP_EPOCHS, CAP_LR),
        "cap-wide": train("yolov3-paddy-lite-wide", "cap-wide", CAP_EPOCHS, CAP_LR),
        "cap-eval": evaluate("cap-eval.json", file43, str(data / "cap-narrow" / "best.pt"),
                             str(data / "cap-wide" / "best.pt")),
        "t3-improved": train("yolov3-paddy-lite", "t3-yolov3-paddy-lite", T3_EPOCHS, T3_LR,
                             "--init-parts", "backbone", "--anchors", "kmeans"),
        "t3-standard": train("yolov3-lite", "t3-yolov3-lite", T3_EPOCHS, T3_LR,
                             "--init-parts", "backbone", "--anchors", "kmeans"),
        "t3-eval": evaluate("t3-eval.json", str(data / "t3-yolov3-paddy-lite" / "best.pt"),
                            str(data / "t3-yolov3-lite" / "best.pt")),
        "size-512": evaluate("size-eval-512x384.json", file43, size=("--img-size", SIZE)),
        "size-640": evaluate("size-eval-640x480.json", file43, size=("--img-size", "640x480")),
        "res-640": train("yolov3-paddy-lite", "res-640", CAP_EPOCHS, CAP_LR, size="640x480"),
        "res-eval": evaluate("res-eval.json", str(data / "res-640" / "best.pt")),
        "size-loop": [pd, "suite", "--tag", "ci", "--weights", file43, "--compare",
                      f"detector.input_size={SIZE},640x480", "--set",
                      "detector.runtime=onnxruntime", "--out", str(data / "size-loop"),
                      "--quiet"],
        "objpos-4": train("yolov3-paddy-lite", "objpos-4", CAP_EPOCHS, CAP_LR,
                          "--obj-pos-weight", "4"),
        "objpos-eval": evaluate("objpos-eval.json", file43, str(data / "cap-narrow" / "best.pt"),
                                str(data / "objpos-4" / "best.pt")),
        "objpos-loop": [pd, "suite", "--scenarios", ",".join(GATED_SCENES), "--compare",
                        f"detector.weights={file43},{data / 'objpos-4' / 'best.pt'}",
                        "--set", "detector.runtime=onnxruntime", "--out",
                        str(data / "objpos-loop"), "--quiet"],
        "objpos-thresholds": [pd, "sweep", "--replay", str(data / "objpos-loop"), "--set",
                              THRESHOLDS, "--out", str(data / "objpos-thresholds"), "--quiet"],
        "objpos-seeds": [pd, "sweep", "--scenarios",
                         ",".join(s for s in GATED_SCENES if s != "empty_field"), "--seeds",
                         CHECK_SEEDS, "--set",
                         f"detector.weights={file43},{data / 'objpos-4' / 'best.pt'}",
                         "--set", "detector.runtime=onnxruntime", "--keep-files", "--out",
                         str(data / "objpos-seeds"), "--quiet"],
        "objpos-seeds-thresholds": [pd, "sweep", "--replay", str(data / "objpos-seeds"),
                                    "--set", THRESHOLDS, "--out",
                                    str(data / "objpos-seeds-thresholds"), "--quiet"],
        "fit-600-data": [pd, "dataset", "--images", "600", "--out", str(data / "fit-600"),
                         "--seed", "31", "--workers", "2", "--frames-per-episode", "3",
                         "--quiet"],
        "fit-600": [pc, "train", "--data", str(data / "fit-600"), "--out",
                    str(data / "fit-600-run"), "--recipe", "sim", "--epochs", "8",
                    "--val-images", "1", "--config", "yolov3-paddy-lite", "--split-block", "3",
                    "--batch-size", BATCH, "--img-size", SIZE, "--precision", precision,
                    "--lr", CAP_LR, "--init", file43, "--no-mosaic", "--no-affine", "--no-hsv",
                    "--no-ema", "--quiet"],
        "fit-600-eval": [pc, "evaluate", "--weights", file43, "--weights",
                         str(data / "fit-600-run" / "last.pt"), "--data", str(data / "fit-600"),
                         "--max-images", "300", "--precision", precision, "--json",
                         str(data / "fit-600-eval-train.json")],
        "fit-600-heldout": evaluate("fit-600-eval-heldout.json", file43,
                                    str(data / "fit-600-run" / "last.pt")),
        **fit_steps("fit-3000", "3000", "32"),
        "pool-14": [pd, "dataset", "--images", "2400", "--out", str(data / "pool-14"),
                    "--seed", "14", "--workers", "2", "--frames-per-episode", "3", "--quiet"],
        "box-ctl": box_ab("box-ctl"),
        "box-4x": box_ab("box-4x", "--box-weight", "0.2"),
        "box-eval": evaluate("box-eval.json", file43, str(data / "box-ctl" / "best.pt"),
                             str(data / "box-4x" / "best.pt")),
        **{f"label-audit-{seed}": [pd, "label-audit", "--images", "300", "--seed", seed,
                                    "--frames-per-episode", "5", "--weights", file43,
                                    "--json", str(data / f"label-audit-{seed}.json")]
           for seed in ("5001", "5002")},
        **{f"ab43-{row}": box_ab(f"ab43/{row}", *flags) for row, flags in AB43_ROWS.items()},
        "ab43-eval": evaluate("ab43-eval.json", str(data / "box-ctl" / "best.pt"),
                              *[str(data / "ab43" / row / "best.pt") for row in AB43_ROWS]),
        "misses": [pd, "detector-misses", "--weights", file43, *heldouts, "--json",
                   str(data / "misses.json")],
    }
