"""`paddysim benchmark [--version v1] [--policy NAME|FILE.zip] [--obs tracks] --out DIR`:
the versioned hazard suite. Each case of scenarios/benchmark/VERSION/ runs as avoidance-env
episodes (one per seed) with the policy in the loop and perception delivered late by the
stack's measured latency (`--latency auto`) or a declared rate and latency (`--rate 6
--latency 170`). Per case: first-detection range, time to a confirmed track, the least
body gap, collisions, contacts with the stopped machine, stop time and time lost; an
overall score (safety × efficiency × progress, docs/benchmark.md). Writes benchmark.json,
summary.md and episodes.jsonl into --out; running the same command again does only the
episodes still missing. `--baseline OLD.json` compares with an earlier benchmark.json.
Exit codes: 0 ok, 1 an episode failed or a regression against --baseline, 2 bad input.
"""

from __future__ import annotations

import argparse

from perception.clitools import bounded, positive
from perception.errors import InputError

OBS = ("tracks", "ground_truth", "pem")


def _latency(text: str) -> str | float:
    """``--latency``: ``auto`` or finite milliseconds >= 0 (the parser refuses others)."""
    if text == "auto":
        return "auto"
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (value >= 0 and value < 1e6):
        raise argparse.ArgumentTypeError(f"expected auto or a number of milliseconds >= 0, "
                                         f"e.g. 170, got {text!r}")
    return value


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``paddysim benchmark``."""
    details = __doc__.split("\n", 1)[1].replace("``", "`")
    p = subparsers.add_parser("benchmark", description=details,
                              help="the hazard benchmark: policy + perception on a fixed "
                                   "suite of hazard cases, one score table")
    p.add_argument("--version", default="v1", help="benchmark version (default v1)")
    p.add_argument("--policy", default="stop_until_clear", metavar="NAME|FILE.zip",
                   help="a baseline (always_go, stop_if_in_path, slow_down_by_ttc, "
                        "stop_until_clear: the default) or a trained policy.zip")
    p.add_argument("--obs", choices=OBS, default="tracks",
                   help="what the policy sees: tracks (render + the perception stack, "
                        "default), ground_truth or pem")
    p.add_argument("--detector", default=None, metavar="KIND",
                   help="yolo, oracle, onnx:FILE.onnx or python:MODULE_OR_FILE.py:FACTORY "
                        "(default: the env's, the shipped YOLO)")
    p.add_argument("--tracker", default=None, metavar="KIND",
                   help="deepsort (default), sort, bytetrack, strongsort or python:…")
    p.add_argument("--set", dest="settings", action="append", default=[], metavar="KEY=VALUE",
                   help="env setting, e.g. goal_distance=20 or "
                        "perception.detector.conf_threshold=0.4")
    p.add_argument("--seeds", default="5", metavar="N|A-B",
                   help="N: seeds 0..N-1 (default 5), or a range / list such as 0-9 or 1,4")
    p.add_argument("--cases", default=None, metavar="A,B", help="only these cases")
    p.add_argument("--out", required=True, help="output folder (resumes when it exists)")
    p.add_argument("--baseline", default=None, metavar="OLD.json",
                   help="an earlier benchmark.json: exit 1 when a case's collision rate rose "
                        "or its first-detection range fell by more than --range-tolerance")
    p.add_argument("--range-tolerance", type=bounded(float, 0.0), default=1.0, metavar="M",
                   help="metres a first-detection range may fall against --baseline (1.0)")
    p.add_argument("--latency", type=_latency, default="auto", metavar="auto|MS",
                   help="perception latency: auto (the stack's median time per frame, "
                        "measured here, rounded up to env steps; 0 without a stack) or ms")
    p.add_argument("--rate", type=positive(float), default=None, metavar="HZ",
                   help="the stack takes a frame this often (default: every env step)")
    p.add_argument("--backend", choices=("serial", "process", "ray"), default="process",
                   help="serial (this process), process (long-lived worker processes, "
                        "default) or ray")
    p.add_argument("--address", default=None, help="Ray cluster to join (with --backend ray)")
    p.add_argument("--workers", type=positive(int), default=None,
                   help="episodes at a time (default: the core count)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=main)


def _seeds(text: str) -> list[int]:
    from paddysim.sweep.grid import parse_seeds

    text = str(text).strip()
    if text.isdigit():
        n = int(text)
        if n < 1:
            raise InputError(f"--seeds {text}: expected 1 or more seeds")
        return list(range(n))
    return parse_seeds(text)


def env_config(args: argparse.Namespace) -> dict:
    """The env config of the benchmark: the env's defaults with the benchmark's own
    (no random delay before the actors' scripts — the cases' triggers time them —, starts
    jittered by 0.3 m, 60 s to finish), the policy file's spaces, then ``--set``; every
    value checked against the env schema."""
    from paddysim.envs.config import merge
    from paddysim.envs.paddy_avoid import env_perception_config
    from paddysim.util.settings import apply_settings

    config = merge({"time_limit": 60.0,
                    "randomize": {"max_delay": 0.0, "start_jitter": 0.3}})
    config["perception"] = env_perception_config(None)
    config["perception"]["pem"] = None
    if args.detector:
        config["perception"]["detector"]["kind"] = args.detector
    if args.tracker:
        config["perception"]["tracker"]["kind"] = args.tracker
    settings = list(args.settings)
    if args.policy.endswith(".zip"):
        from paddysim.rl.saved import env_overrides, read_meta, read_state

        read_meta(args.policy)
        read_state(args.policy)
        settings = [f"{k}={str(v).lower() if isinstance(v, bool) else v}"
                    for k, v in env_overrides(args.policy).items()] + settings
    config = apply_settings(config, settings, forbidden=("obs", "scenario"))
    config = merge(config)  # the whole config through the schema once more
    perception = dict(config["perception"] or {})
    pem = perception.pop("pem", None)
    config["perception"] = {**env_perception_config(perception), "pem": pem}
    return config


def main(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    from paddysim.envs import policies
    from paddysim.hazard import benchmark as bench
    from paddysim.hazard import benchmark_score as scoring
    from paddysim.hazard.benchmark_backends import make_backend
    from paddysim.hazard.benchmark_cases import load_cases

    if not args.policy.endswith(".zip") and args.policy not in policies.POLICIES:
        raise InputError(f"--policy {args.policy!r}: not a baseline ({', '.join(policies.POLICIES)})"
                         " nor a .zip policy file")
    seeds = _seeds(args.seeds)
    latency = args.latency
    if args.rate is not None and latency == "auto" and args.obs != "tracks":
        raise InputError("--rate needs a perception stack (--obs tracks) or --latency MS")
    only = [c.strip() for c in args.cases.split(",") if c.strip()] if args.cases else None
    cases = load_cases(args.version, only)
    baseline = None
    if args.baseline:
        baseline = _read_baseline(Path(args.baseline))
    config = env_config(args)
    pc = config["perception"]
    labels = {"detector": pc["detector"]["kind"], "tracker": pc["tracker"]["kind"]} \
        if args.obs == "tracks" else {}
    setup = bench.BenchmarkSetup(args.version, cases, seeds, args.policy, args.obs, config,
                                 latency, args.rate, labels)
    backend = make_backend(args.backend, args.workers, args.address)
    total = len(cases) * len(seeds)
    bar = None
    if not args.quiet and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=total, unit="episode", desc="benchmark", file=sys.stderr)
    try:
        report = bench.run_benchmark(setup, Path(args.out), backend,
                                     (lambda _row: bar.update(1)) if bar else None)
    finally:
        if bar is not None:
            bar.close()
    print(bench.summary_markdown(report))
    code = 0
    if report["failed"]:
        print(f"{report['failed']} episode(s) failed (see {Path(args.out) / bench.EPISODES}); "
              "run the same command again to retry them", file=sys.stderr)
        code = 1
    if baseline is not None:
        found = scoring.regressions(report, baseline, args.range_tolerance)
        if found:
            print(f"regressions against {args.baseline}:")
            for line in found:
                print(f"  - {line}")
            code = 1
        else:
            print(f"no regression against {args.baseline}")
    return code


def _read_baseline(path) -> dict:
    """An earlier benchmark.json, or InputError naming the file."""
    import json

    if not path.is_file():
        raise InputError(f"--baseline {path}: no such file")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError(f"--baseline {path}: not a JSON file ({err})") from None
    if not isinstance(data, dict) or not isinstance(data.get("cases"), dict):
        raise InputError(f"--baseline {path}: not a benchmark.json (no cases mapping)")
    for name, case in data["cases"].items():
        for key in ("collision_rate", "first_detection_range_m"):
            v = case.get(key) if isinstance(case, dict) else "?"
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
                raise InputError(f"--baseline {path}, cases.{name}.{key}: expected a number "
                                 f"or null, got {v!r}")
    return data
