"""`paddysim pem fit RUN_DIR… --out pem.json`, `paddysim pem report pem.json` and
`paddysim pem validate`: the perception error model that ``obs="pem"`` samples from (see
:mod:`paddysim.pem`), and its check against the real stack (:mod:`paddysim.pem.validate`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from perception.clitools import fraction, positive, seed


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("pem", help="perception error model: fit from runs, report")
    sub = p.add_subparsers(dest="pem_command", required=True)
    f = sub.add_parser("fit", help="fit a model from closed-loop run folders")
    f.add_argument("runs", nargs="+", metavar="RUN_DIR", help="run folders (gt.jsonl, "
                   "det.txt, tracks.txt), e.g. from `paddysim run scenario NAME --out DIR`")
    f.add_argument("--out", required=True, help="the model file to write (pem.json)")
    f.add_argument("--match-iou", type=fraction, default=0.3, help="box match IoU (0.3)")
    f.set_defaults(func=fit_main)
    r = sub.add_parser("report", help="print a model's figures and draw its curves")
    r.add_argument("model", help="a pem.json")
    r.add_argument("--out", default=None, help="PNG to write (default: next to the model)")
    r.set_defaults(func=report_main)
    v = sub.add_parser("validate", help="baselines under pem and under real tracks on the "
                       "same seeds: collision rates side by side")
    v.add_argument("--policies", default="always_go,stop_if_in_path,slow_down_by_ttc,"
                   "stop_until_clear", help="comma-separated baselines or policy.zip files "
                   "(default: every baseline)")
    v.add_argument("--scenarios", default="head_on_approach,encounters:heldout",
                   help="comma-separated scenarios or families (default: head_on_approach,"
                   "encounters:heldout)")
    v.add_argument("--episodes", type=positive(int), default=10, help="episodes per cell and mode (10)")
    v.add_argument("--seed", type=seed, default=0, help="seed of the first episode (0)")
    v.add_argument("--modes", default="ground_truth,pem,tracks",
                   help="observation modes (default: ground_truth,pem,tracks)")
    v.add_argument("--model", default=None, help="the pem.json (default: the shipped one)")
    v.add_argument("--tolerance", type=fraction, default=0.1,
                   help="|pem − tracks| collision rate for a cell to agree (0.1)")
    v.add_argument("--set", dest="settings", action="append", default=[], metavar="KEY=VALUE",
                   help="env setting, as for eval-policy")
    v.add_argument("--json", dest="json_out", default=None,
                   help="write the JSON here (rewritten after every cell)")
    v.add_argument("--check", action="store_true",
                   help="exit 1 when a compared cell disagrees")
    v.add_argument("--quiet", action="store_true", help="no progress bar")
    v.set_defaults(func=validate_main)


def fit_main(args: argparse.Namespace) -> int:
    from paddysim.pem.fit import fit
    from paddysim.pem.model import PerceptionErrorModel
    from paddysim.pem.report import summary
    from paddysim.util.fileio import write_json_atomic
    from perception.errors import InputError

    if not 0.0 < args.match_iou < 1.0:
        raise InputError(f"--match-iou must lie in (0, 1), got {args.match_iou}")
    data = fit(args.runs, min_iou=args.match_iou)
    model = PerceptionErrorModel(data, args.out)  # the file it writes loads back
    write_json_atomic(Path(args.out), data)
    print(summary(model))
    return 0


def report_main(args: argparse.Namespace) -> int:
    from paddysim.pem.model import PerceptionErrorModel
    from paddysim.pem.report import plot, summary

    model = PerceptionErrorModel.load(args.model)
    out = Path(args.out) if args.out else Path(args.model).with_suffix(".png")
    print(summary(model))
    print(f"  curves: {plot(model, out)}")
    return 0


def _list(text: str, flag: str) -> list[str]:
    from perception.errors import InputError

    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise InputError(f"{flag} is empty")
    return items


def validate_main(args: argparse.Namespace) -> int:
    import sys

    from paddysim.commands.eval_policy import env_config
    from paddysim.envs import family, policies
    from paddysim.pem import validate
    from paddysim.pem.model import DEFAULT_FILE, PerceptionErrorModel
    from paddysim.rl.saved import read_meta, read_state
    from paddysim.scenario import load_scenario
    from paddysim.util.fileio import write_json_atomic
    from perception.errors import InputError

    names = _list(args.policies, "--policies")
    for name in names:
        if name.endswith(".zip"):
            read_meta(name)
            read_state(name)
        elif name not in policies.POLICIES:
            raise InputError(f"--policies: unknown policy {name!r}; the baselines are: "
                             f"{', '.join(policies.POLICIES)}")
    scenarios = _list(args.scenarios, "--scenarios")
    for s in scenarios:
        if family.parse(s) is None:
            load_scenario(s)
    modes = _list(args.modes, "--modes")
    for m in modes:
        if m not in validate.MODES:
            raise InputError(f"--modes: {m!r} is not one of {', '.join(validate.MODES)}")
    if args.episodes < 1 or args.seed < 0:
        raise InputError("--episodes must be 1 or more and --seed 0 or more")
    if not 0.0 <= args.tolerance <= 1.0:
        raise InputError(f"--tolerance must lie in [0, 1], got {args.tolerance}")
    model = args.model or str(DEFAULT_FILE)
    PerceptionErrorModel.load(model)  # a bad model file fails before any episode
    args.scenario = scenarios[0]
    config = env_config(args)
    config["perception"]["pem"] = model
    report = {"model": model, "episodes": args.episodes,
              "seeds": [args.seed, args.seed + args.episodes - 1], "tolerance": args.tolerance,
              "modes": modes, "policies": names, "scenarios": scenarios,
              "detector": config["perception"]["detector"]["kind"], "rows": []}
    bar = None
    if not args.quiet and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=args.episodes * len(modes) * len(names) * len(scenarios),
                   unit="episode", file=sys.stderr)
    try:
        for s in scenarios:
            for name in names:
                report["rows"].append(validate.cell(name, s, modes, args.episodes, args.seed,
                                                    config, args.tolerance,
                                                    bar.update if bar else None))
                validate.tally(report)
                if args.json_out:
                    write_json_atomic(Path(args.json_out), report)
    finally:
        if bar is not None:
            bar.close()
    print(f"pem validation: {args.episodes} episodes per cell (seeds {report['seeds'][0]}.."
          f"{report['seeds'][1]}), model {model}, tolerance {args.tolerance}")
    print(validate.markdown(report))
    print(f"{report['agreeing']} of {report['compared']} compared cells agree")
    return 1 if args.check and report["agreeing"] < report["compared"] else 0
