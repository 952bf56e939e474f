"""`paddysim pem fit RUN_DIR… --out pem.json`, `paddysim pem report pem.json` and
`paddysim pem validate`: the perception error model that ``obs="pem"`` samples from (see
:mod:`paddysim.pem`), and its check against the real stack (:mod:`paddysim.pem.validate`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from perception.clitools import fraction, non_negative, positive, seed


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("pem", help="perception error model: fit from runs, report")
    sub = p.add_subparsers(dest="pem_command", required=True)
    f = sub.add_parser("fit", help="fit a model from closed-loop run folders")
    f.add_argument("runs", nargs="+", metavar="RUN_DIR", help="run folders (gt.jsonl, "
                   "det.txt, tracks.txt), e.g. from `paddysim run scenario NAME --out DIR`")
    f.add_argument("--out", required=True, help="the model file to write (pem.json)")
    f.add_argument("--match-iou", type=fraction, default=0.3, help="box match IoU (0.3)")
    f.add_argument("--geometry", default=None, metavar="CHECK.json",
                   help="the JSON of `pem visibility-check`: its projected-cylinder vs "
                   "amodal-box offsets go into the model, so the sampler applies the fitted "
                   "edge biases to an estimate of the amodal box")
    f.add_argument("--border", action="store_true",
                   help="also fit box_border: the box bottom of a body cut by the image's "
                   "bottom edge from the real tracks' quantiles instead of the clipped "
                   "edge bias (not in the shipped model: see assets/pem/pem.md)")
    f.set_defaults(func=fit_main)
    c = sub.add_parser("visibility-check", help="render episodes and measure the sampler's "
                       "geometry (visibility stand-in, projected box) against the renderer")
    c.add_argument("--scenarios", default="head_on_approach,two_farmers_overlap,"
                   "identity_hidden_by_buffalo", help="comma-separated scenarios")
    c.add_argument("--seed", type=seed, default=0, help="episode seed (0)")
    c.add_argument("--steps", type=positive(int), default=150, help="steps per episode (150)")
    c.add_argument("--speed", type=non_negative, default=1.0, help="constant speed command, m/s (1.0)")
    c.add_argument("--json", dest="json_out", required=True, help="the summary to write")
    c.set_defaults(func=visibility_check_main)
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
                   help="write the JSON here (rewritten after every job); an existing file "
                   "of the same settings is resumed: only the missing jobs run")
    v.add_argument("--reuse", default=None, metavar="OLD.json",
                   help="take the ground_truth and tracks jobs of an earlier validation "
                   "JSON of the same settings with another model (they do not depend on "
                   "it): a refitted model is validated by its pem jobs alone")
    v.add_argument("--workers", type=positive(int), default=1,
                   help="jobs (policy, scenario, mode) at a time, each in a fresh process "
                   "with one thread per pool (1: all here)")
    v.add_argument("--check", action="store_true",
                   help="exit 1 when a compared cell disagrees")
    v.add_argument("--quiet", action="store_true", help="no progress bar")
    v.add_argument("--per-variable", nargs="+", default=None, metavar="RUN_DIR",
                   help="instead of policies: each fitted quantity by range bin on these "
                   "held-out run folders (no fit may have used them): KS and Wasserstein "
                   "distances pem vs real tracks and the noise floor KS(real, real); "
                   "writes --json, --markdown and --plot")
    v.add_argument("--markdown", default=None, help="with --per-variable: the table file")
    v.add_argument("--plot", default=None, help="with --per-variable: the PNG (default: "
                   "next to --json, else per-variable.png)")
    v.set_defaults(func=validate_main)


def fit_main(args: argparse.Namespace) -> int:
    from paddysim.pem.fit import fit
    from paddysim.pem.model import PerceptionErrorModel
    from paddysim.pem.report import summary
    from paddysim.util.fileio import write_json_atomic
    from perception.errors import InputError

    if not 0.0 < args.match_iou < 1.0:
        raise InputError(f"--match-iou must lie in (0, 1), got {args.match_iou}")
    check = None
    if args.geometry:  # read before the fit, so a bad file fails at once
        import json

        from perception.yamlio import read_text_checked

        try:
            check = json.loads(read_text_checked(Path(args.geometry), "--geometry", 64 << 20))
        except (json.JSONDecodeError, RecursionError, ValueError) as err:
            reason = "nested too deeply" if isinstance(err, RecursionError) else err
            raise InputError(f"--geometry {args.geometry}: not JSON ({reason})") from None
        if not isinstance(check, dict) or not isinstance(check.get("geometry"), dict):
            raise InputError(f"--geometry {args.geometry}: field geometry is missing (write "
                             "the file with `paddysim pem visibility-check --json FILE`)")
    data = fit(args.runs, min_iou=args.match_iou, border=args.border)
    if check is not None:
        data["geometry"] = check["geometry"]
        data["visibility_stand_in"] = {k: check.get(k) for k in ("samples", "stand_in",
                                                                 "in_image")}
    model = PerceptionErrorModel(data, args.out)  # the file it writes loads back
    write_json_atomic(Path(args.out), data)
    print(summary(model))
    return 0


def visibility_check_main(args: argparse.Namespace) -> int:
    import json

    from paddysim.pem import visibility_check
    from paddysim.scenario import load_scenario
    from paddysim.util.fileio import write_json_atomic

    names = _list(args.scenarios, "--scenarios")
    for name in names:
        load_scenario(name)
    rows = []
    for name in names:
        rows.extend(visibility_check.samples(name, args.seed, args.steps, (args.speed, 0.0)))
    report = {"scenarios": names, "seed": args.seed, "steps": args.steps,
              **visibility_check.summarise(rows)}
    write_json_atomic(Path(args.json_out), report)
    print(json.dumps({k: report.get(k) for k in ("samples", "stand_in", "in_image")}))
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


def per_variable_main(args: argparse.Namespace) -> int:
    from paddysim.pem import variables
    from paddysim.pem.model import DEFAULT_FILE, PerceptionErrorModel
    from paddysim.util.fileio import write_json_atomic
    from perception.errors import InputError

    model = PerceptionErrorModel.load(args.model or DEFAULT_FILE)
    used = {Path(p).resolve() for p in model.data["fitted_from"]["runs"]}
    overlap = [p for p in args.per_variable if Path(p).resolve() in used]
    if overlap:
        raise InputError(f"--per-variable: {', '.join(overlap)} were used to fit "
                         f"{model.source}; validate on held-out run folders")
    report = variables.validate(model, args.per_variable, seed=args.seed)
    table = variables.markdown(report)
    if args.json_out:
        write_json_atomic(Path(args.json_out), report)
    if args.markdown:
        Path(args.markdown).write_text(table + "\n")
    out = Path(args.plot) if args.plot else (Path(args.json_out).with_suffix(".png")
                                             if args.json_out else Path("per-variable.png"))
    print(f"per-variable validation of {model.source} (version {model.version}) on "
          f"{len(args.per_variable)} held-out runs; a bin passes when KS(pem, real) <= "
          f"KS(real, real) + {variables.MARGIN}, judged with >= {variables.MIN_SAMPLES} "
          "samples on each side")
    print(table)
    print(f"{report['passing']} of {report['judged']} judged bins pass ({report['within_floor']} of "
          f"{report['compared']} bins of any size within the floor + margin); plot: "
          f"{variables.plot(report, out)}")
    return 1 if args.check and report["passing"] < report["judged"] else 0


def _resumed(json_out: str | None, fingerprint: dict) -> dict:
    """The finished jobs of an earlier ``--json`` run with the same settings; {} when
    there is none. A file of other settings is refused rather than overwritten."""
    from perception.errors import InputError

    path = Path(json_out) if json_out else None
    if path is None or not path.is_file():
        return {}
    try:
        old = _validation_json(path, "--json")
    except InputError as err:
        raise InputError(f"{err}; use another file") from None
    if old.get("fingerprint") != fingerprint:
        raise InputError(f"--json {path}: {_differs(fingerprint, old.get('fingerprint') or {})}"
                         "; resuming would mix the two. Use another file or the same flags "
                         "as before.")
    return dict(old["results"])


def _reused(path: str | None, fingerprint: dict) -> dict:
    """The model-independent jobs (ground truth, real tracks) of the validation JSON at
    ``path`` (``--reuse``), whose settings must equal ``fingerprint`` in everything but
    the model's bytes; {} without a path."""
    from paddysim.pem.validate import MODEL_FREE_MODES
    from perception.errors import InputError

    if path is None:
        return {}
    old = _validation_json(Path(path), "--reuse")
    theirs = {k: v for k, v in (old.get("fingerprint") or {}).items() if k != "model_sha256"}
    mine = {k: v for k, v in fingerprint.items() if k != "model_sha256"}
    if theirs != mine:
        raise InputError(f"--reuse {path}: {_differs(mine, theirs)}; its ground-truth and "
                         "real-track jobs would not be those of this validation. Use the "
                         "same --episodes, --seed and --set as it did.")
    return {k: v for k, v in old["results"].items() if k.rsplit("|", 1)[-1] in
            MODEL_FREE_MODES}


def _validation_json(path: Path, flag: str) -> dict:
    """An earlier validation JSON (a ``results`` mapping); InputError naming ``flag``."""
    from perception.errors import InputError

    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError(f"{flag} {path}: cannot be read as a validation JSON ({err})"
                         ) from None
    if not isinstance(old, dict) or not isinstance(old.get("results"), dict):
        raise InputError(f"{flag} {path}: holds no resumable results (no 'results' "
                         "mapping)")
    return old


def _differs(mine: dict, theirs: dict) -> str:
    """'holds a validation of other settings (differs in A, B)'."""
    from paddysim.util.settings import differing_keys

    return ("holds a validation of other settings (differs in "
            f"{', '.join(differing_keys(mine, theirs))})")


def _run_pool(todo: list, args, config: dict, results: dict, publish, bar) -> None:
    """The jobs on ``args.workers`` fresh processes (spawned, one thread per pool)."""
    import multiprocessing
    import os
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    from paddysim.pem import validate
    from paddysim.sweep.worker import THREAD_VARIABLES

    os.environ.update(THREAD_VARIABLES)  # inherited by the spawned workers
    with ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("spawn")
                             ) as pool:
        pending = {pool.submit(validate.run_job_in_worker,
                               (name, s, m, args.episodes, args.seed, config))
                   for name, s, m in todo}
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    key, summary = fut.result()
                    results[key] = summary
                    publish()
                    if bar is not None:
                        bar.update(args.episodes)
        finally:
            for fut in pending:
                fut.cancel()


def validate_main(args: argparse.Namespace) -> int:
    import sys

    if args.per_variable:
        return per_variable_main(args)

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
    from paddysim.loop.pipeline import stack_identity
    from perception.fileio import file_sha256

    # what a job's result depends on: the model's bytes (not its path, so that a clone
    # resumes), the seeds and the env settings (not the scenario: each job names its own),
    # and the files and arithmetic the stack's settings resolve to (a new default encoder
    # or precision must not be mixed with jobs of the old one)
    env_settings = {k: v for k, v in config.items() if k != "scenario"}
    env_settings["perception"] = {k: v for k, v in config["perception"].items() if k != "pem"}
    fingerprint = json.loads(json.dumps(
        {"model_sha256": file_sha256(Path(model)), "episodes": args.episodes,
         "first_seed": args.seed, "config": env_settings,
         "stack": stack_identity(config["perception"])}, default=str))
    results = {**_reused(args.reuse, fingerprint), **_resumed(args.json_out, fingerprint)}
    report = {"model": model, "episodes": args.episodes,
              "seeds": [args.seed, args.seed + args.episodes - 1], "tolerance": args.tolerance,
              "modes": modes, "policies": names, "scenarios": scenarios,
              "detector": config["perception"]["detector"]["kind"],
              "fingerprint": fingerprint, "rows": [], "results": results}
    # real tracks first: the longest jobs, so that the pool's tail is short
    todo = [(name, s, m) for m in sorted(modes, key=lambda m: m != "tracks")
            for s in scenarios for name in names
            if validate.job_key(name, s, m) not in results]

    def publish() -> None:
        report["rows"] = [validate.make_row(name, s, modes, results, args.tolerance)
                          for s in scenarios for name in names]
        validate.tally(report)
        if args.json_out:
            write_json_atomic(Path(args.json_out), report)

    bar = None
    if not args.quiet and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=args.episodes * len(todo), unit="episode", file=sys.stderr)
    try:
        if args.workers > 1 and len(todo) > 1:
            _run_pool(todo, args, config, results, publish, bar)
        else:
            for name, s, m in todo:
                results[validate.job_key(name, s, m)] = validate.run_job(
                    name, s, m, args.episodes, args.seed, config, bar.update if bar else None)
                publish()
        publish()
    finally:
        if bar is not None:
            bar.close()
    print(f"pem validation: {args.episodes} episodes per cell (seeds {report['seeds'][0]}.."
          f"{report['seeds'][1]}), model {model}, tolerance {args.tolerance}")
    print(validate.markdown(report))
    print(f"{report['agreeing']} of {report['compared']} compared cells agree")
    return 1 if args.check and report["agreeing"] < report["compared"] else 0
