"""`paddysim run scenario NAME|FILE …`: one closed-loop run into a run folder."""

from __future__ import annotations

import argparse
import re
from pathlib import Path
from typing import TYPE_CHECKING

from paddysim.commands.options import (
    add_perception_arguments,
    add_scoring_arguments,
    config_from_flags,
    positive,
)
from perception.clitools import seed
from perception.errors import InputError

if TYPE_CHECKING:
    from paddysim.loop import runner


def _size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"(\d+)[xX](\d+)", text)
    if not m or not (32 <= int(m[1]) <= 4096 and 32 <= int(m[2]) <= 4096):
        raise argparse.ArgumentTypeError(f"--size expects WxH such as 640x480, got {text!r}")
    return int(m[1]), int(m[2])


def add_run_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=seed, default=None, help="override the scenario's seed")
    length = p.add_mutually_exclusive_group()
    length.add_argument("--duration", type=positive(float), default=None, help="seconds")
    length.add_argument("--frames", type=positive(int), default=None, help="camera frames")
    p.add_argument("--no-video", action="store_true", help="skip video.mp4")
    p.add_argument("--no-reflection", action="store_true", help="no water reflections")
    p.add_argument("--size", type=_size, default=None, help="image size WxH (640x480)")
    p.add_argument("--draw-gt", action="store_true", help="draw ground truth in the video")
    add_perception_arguments(p)
    add_scoring_arguments(p)
    p.add_argument("--overlap", action=argparse.BooleanOptionalAction, default=True,
                   help="perceive frame t in a worker process while frame t+1 renders")
    p.add_argument("--replay", default=None, metavar="RUN_DIR",
                   help="no rendering, no detector: run the tracker on RUN_DIR's recorded "
                        "det.txt and score it against RUN_DIR's ground truth")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("run", help="run one scenario (closed loop) into a run folder")
    p.add_argument("what", choices=["scenario"], help="what to run")
    p.add_argument("name", help="a shipped scenario name or the path of a scenario file")
    p.add_argument("--out", default=None,
                   help="run folder (default runs/NAME-STAMP); must not exist or be empty")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --out folder whole (its old files are removed "
                        "once the run is complete)")
    add_run_arguments(p)
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from paddysim.loop import runner
    from paddysim.scenario import load_scenario

    if args.seed is not None and args.seed < 0:
        raise InputError("--seed must be 0 or more")
    config = config_from_flags(args)
    options = runner.RunOptions(frames=args.frames, video=not args.no_video,
                                draw_gt=args.draw_gt, progress=False if args.quiet else None,
                                min_visibility=args.min_visibility, min_height=args.min_height)
    if args.replay:
        report, out = _replay(args, config, options)
    else:
        scenario = load_scenario(args.name).with_overrides(
            seed=args.seed, duration=args.duration, size=args.size,
            reflections=False if args.no_reflection else None)
        out = _out_dir(args, scenario)
        perception = make_perception(config, scenario.seed, args.overlap)
        report = runner.run(scenario, out, options, perception, overwrite=args.overwrite)
    from paddysim.report import write_report_after

    write_report_after(out)  # the run folder is complete and in place: its page beside it
    files = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    print_summary(report, out, files)
    return 0


def _out_dir(args: argparse.Namespace, scenario, suffix: str = "") -> Path:
    """The run folder, checked before any work starts (see
    :func:`perception.fileio.check_out_dir`)."""
    from paddysim.loop import runner
    from perception.fileio import check_out_dir

    out = Path(args.out) if args.out else runner.default_run_dir(scenario, suffix=suffix)
    return check_out_dir(out, args.overwrite)


def _replay(args: argparse.Namespace, config: dict, options: runner.RunOptions):
    from paddysim.loop.replay import RecordedRun, check_scenario, replay_run

    for flag, given in (("--seed", args.seed is not None), ("--duration", args.duration),
                        ("--size", args.size), ("--no-reflection", args.no_reflection),
                        ("--draw-gt", args.draw_gt), ("--weights", args.weights),
                        ("--detector", args.detector != "yolo"),
                        ("--encoder", args.encoder != "auto")):
        if given:
            raise InputError(f"--replay: {flag} changes what was recorded; a replay runs only "
                             "the tracker (set it with --tracker and --set tracker.…)")
    run = RecordedRun(args.replay)
    check_scenario(run, args.name)
    out = _out_dir(args, run.scenario, suffix="-replay")
    recorded, target = run.dir.resolve(), out.resolve()
    if target == recorded or target in recorded.parents:
        raise InputError(f"--out {out}: is or holds the recorded run {run.dir}; a replay "
                         "writes a run folder of its own, so choose another folder")
    return replay_run(run.dir, out, config, options, overwrite=args.overwrite), out


def make_perception(config: dict, seed: int, overlap: bool):
    """The perception stage of a run: inline, or in a worker beside the renderer."""
    from paddysim.loop import pipeline

    if overlap:
        from paddysim.loop.overlap import OverlappedPerception

        config["detector"]["threads"] = 1  # one core each: the renderer and the network
        return OverlappedPerception(config, seed, threads=1)
    return pipeline.build(config, seed)


def print_summary(report: dict, out: Path, files: list[str]) -> None:
    t = report["timing"]
    print(f"run folder: {out}")
    speed = f"replay {t['e2e_fps']} FPS" if t.get("replay") else \
        f"render {t['render_fps']} FPS, end to end {t['e2e_fps']} FPS"
    print(f"  {report['frames']} frames of {report['scenario']} (seed {report['seed']}): "
          f"{speed}")
    det, trk = report.get("detection"), report.get("tracking")
    if det:
        print(f"  detection: mIoU {det['mIoU']:.3f} (matched {det['mIoU_matched']:.3f}), "
              f"precision {det['precision']:.3f}, recall {det['recall']:.3f}, "
              f"AP50 {det['AP50']:.3f}")
    if trk:
        print(f"  tracking:  MOTA {trk['MOTA']:.3f}, IDF1 {trk['IDF1']:.3f}, "
              f"HOTA {trk['HOTA']:.3f}, IDSW {trk['IDSW']}, FP {trk['FP']}, FN {trk['FN']}")
    print(f"  files: {', '.join(files)}")
