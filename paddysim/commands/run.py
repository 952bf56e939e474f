"""`paddysim run scenario NAME|FILE …`: one closed-loop run into a run folder."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from paddysim import runner
from paddysim.scenario import load_scenario
from perception.errors import InputError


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
    options = runner.RunOptions(frames=args.frames, video=not args.no_video,
                                draw_gt=True, progress=False if args.quiet else None)
    report = runner.run(scenario, out, options)
    files = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    t = report["timing"]
    print(f"run folder: {out}")
    print(f"  {report['frames']} frames of {scenario.name} (seed {scenario.seed}), "
          f"render {t['render_fps']} FPS")
    print(f"  files: {', '.join(files)}")
    return 0
