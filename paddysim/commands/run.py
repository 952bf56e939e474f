"""`paddysim run scenario NAME|FILE …`: one closed-loop run into a run folder."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from paddysim import pipeline, runner
from paddysim.scenario import load_scenario
from perception.errors import InputError
from perception.tracking.registry import BUILTIN_TRACKERS


def _size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"(\d+)[xX](\d+)", text)
    if not m or not (32 <= int(m[1]) <= 4096 and 32 <= int(m[2]) <= 4096):
        raise argparse.ArgumentTypeError(f"--size expects WxH such as 640x480, got {text!r}")
    return int(m[1]), int(m[2])


def _positive(kind):
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a {kind.__name__}, got {text!r}") from None
        if value <= 0:
            raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
        return value
    return parse


def add_run_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    length = p.add_mutually_exclusive_group()
    length.add_argument("--duration", type=_positive(float), default=None, help="seconds")
    length.add_argument("--frames", type=_positive(int), default=None, help="camera frames")
    p.add_argument("--no-video", action="store_true", help="skip video.mp4")
    p.add_argument("--no-reflection", action="store_true", help="no water reflections")
    p.add_argument("--size", type=_size, default=None, help="image size WxH (640x480)")
    p.add_argument("--draw-gt", action="store_true", help="draw ground truth in the video")
    p.add_argument("--detector", choices=["yolo", "oracle"], default="yolo",
                   help="yolo (trained weights) or oracle (ground truth + configured noise)")
    p.add_argument("--weights", default=None, help="detector weights (default: shipped)")
    p.add_argument("--tracker", choices=list(BUILTIN_TRACKERS), default="deepsort",
                   help="tracker variant (perception.tracking.registry); = --set tracker.kind")
    p.add_argument("--encoder", choices=["auto", "cnn", "histogram", "constant"], default="auto",
                   help="appearance descriptor for deep SORT (auto: shipped CNN if present)")
    p.add_argument("--set", dest="settings", action="append", default=[], metavar="KEY=VALUE",
                   help="perception setting, e.g. oracle.box_noise=0.05 or tracker.max_age=15")
    p.add_argument("--min-visibility", type=float, default=0.25, help="scoring: GT visibility")
    p.add_argument("--min-height", type=float, default=10.0, help="scoring: GT height (px)")
    p.add_argument("--overlap", action=argparse.BooleanOptionalAction, default=True,
                   help="perceive frame t in a worker process while frame t+1 renders")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("run", help="run one scenario (closed loop) into a run folder")
    p.add_argument("what", choices=["scenario"], help="what to run")
    p.add_argument("name", help="a shipped scenario name or the path of a scenario file")
    p.add_argument("--out", default=None, help="run folder (default runs/NAME-STAMP)")
    add_run_arguments(p)
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    if args.seed is not None and args.seed < 0:
        raise InputError("--seed must be 0 or more")
    scenario = load_scenario(args.name).with_overrides(
        seed=args.seed, duration=args.duration, size=args.size,
        reflections=False if args.no_reflection else None)
    out = Path(args.out) if args.out else runner.default_run_dir(scenario)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a folder")
    perception = make_perception(perception_config(args), scenario.seed, args.overlap)
    options = runner.RunOptions(frames=args.frames, video=not args.no_video,
                                draw_gt=args.draw_gt, progress=False if args.quiet else None,
                                min_visibility=args.min_visibility, min_height=args.min_height)
    report = runner.run(scenario, out, options, perception)
    files = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    print_summary(report, out, files)
    return 0


def make_perception(config: dict, seed: int, overlap: bool):
    """The perception stage of a run: inline, or in a worker beside the renderer."""
    if overlap:
        from paddysim.overlap import OverlappedPerception

        config["detector"]["threads"] = 1  # one core each: the renderer and the network
        return OverlappedPerception(config, seed, threads=1)
    return pipeline.build(config, seed)


def parse_value(text: str):
    """A --set value: YAML scalars (numbers, true/false, null) or a plain string."""
    import yaml

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def perception_config(args: argparse.Namespace) -> dict:
    """The perception settings from the run flags (see :func:`pipeline.default_config`)."""
    config = pipeline.default_config()
    config["detector"]["kind"] = args.detector
    config["detector"]["weights"] = args.weights
    config["tracker"]["kind"] = args.tracker
    config["encoder"]["kind"] = {"cnn": "cnn", "auto": "auto", "histogram": "histogram",
                                 "constant": "constant"}[args.encoder]
    for item in args.settings:
        key, sep, value = item.partition("=")
        if not sep:
            raise InputError(f"--set {item!r}: expected KEY=VALUE")
        pipeline.set_dotted(config, key.strip(), parse_value(value))
    return config


def print_summary(report: dict, out: Path, files: list[str]) -> None:
    t = report["timing"]
    print(f"run folder: {out}")
    print(f"  {report['frames']} frames of {report['scenario']} (seed {report['seed']}): "
          f"render {t['render_fps']} FPS, end to end {t['e2e_fps']} FPS")
    det, trk = report.get("detection"), report.get("tracking")
    if det:
        print(f"  detection: mIoU {det['mIoU']:.3f} (matched {det['mIoU_matched']:.3f}), "
              f"precision {det['precision']:.3f}, recall {det['recall']:.3f}, "
              f"AP50 {det['AP50']:.3f}")
    if trk:
        print(f"  tracking:  MOTA {trk['MOTA']:.3f}, IDF1 {trk['IDF1']:.3f}, "
              f"HOTA {trk['HOTA']:.3f}, IDSW {trk['IDSW']}, FP {trk['FP']}, FN {trk['FN']}")
    print(f"  files: {', '.join(files)}")
