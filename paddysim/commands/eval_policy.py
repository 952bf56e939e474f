"""`paddysim eval-policy NAME --scenario S --episodes N [--obs …]`: a baseline policy's
collision rate, contacts with the stopped machine, near misses, the gap it kept between the
bodies, time to finish and perception gap on PaddyAvoid-v0 (what each figure means:
:mod:`paddysim.envs.evaluate`).

Episodes are seeds ``--seed``, ``--seed`` + 1, …; each seed randomises the scenario's
actors (see :mod:`paddysim.envs.randomize`) and the world's noise, identically in every
observation mode. Unless ``--no-gap``, the policy also runs with the other feature mode so
that the perception gap (collision rate with tracks minus with ground truth) is reported.
"""

from __future__ import annotations

import argparse
import sys

from perception.clitools import seed
from perception.errors import InputError

OBS = ("ground_truth", "tracks", "image", "pem")


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected 1 or more, got {text!r}")
    return value


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("eval-policy", help="score a baseline avoidance policy "
                              "(collision rate, perception gap)")
    p.add_argument("name", help="a baseline (always_go, stop_if_in_path, slow_down_by_ttc, "
                   "stop_until_clear) or a trained policy file (DIR/policy.zip)")
    p.add_argument("--scenario", required=True, help="a shipped scenario name or a file")
    p.add_argument("--episodes", type=_count, default=10, help="episodes per mode (10)")
    p.add_argument("--obs", choices=OBS, default="ground_truth", help="observation mode")
    p.add_argument("--seed", type=seed, default=0, help="seed of the first episode (0)")
    p.add_argument("--no-gap", action="store_true",
                   help="run only --obs (no perception gap: skips the slow tracks mode)")
    p.add_argument("--set", dest="settings", action="append", default=[], metavar="KEY=VALUE",
                   help="env setting, e.g. step_aside.enabled=true, action=discrete or "
                        "perception.oracle.miss_rate=0.2")
    p.add_argument("--tracker", default=None, metavar="KIND",
                   help="tracker variant for --obs tracks (default: the env's, deepsort)")
    p.add_argument("--json", dest="json_out", default=None, help="also write the JSON here")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=main)


def env_config(args: argparse.Namespace) -> dict:
    """The env config from the flags (``--set`` keys are checked against the defaults)."""
    from paddysim.envs.config import default_config
    from paddysim.envs.paddy_avoid import env_perception_config
    from paddysim.util.settings import apply_settings

    config = default_config()
    config["perception"] = env_perception_config(None)
    config["perception"]["pem"] = None  # obs="pem": the model file (None: the shipped one)
    config["scenario"] = args.scenario
    if getattr(args, "tracker", None):
        config["perception"]["tracker"]["kind"] = args.tracker
    return apply_settings(config, args.settings, forbidden=("obs", "scenario"))


def main(args: argparse.Namespace) -> int:
    from paddysim.envs import evaluate, policies
    from paddysim.scenario import load_scenario
    from paddysim.util.fileio import write_json_atomic

    if args.name.endswith(".zip"):
        from paddysim.rl.saved import env_overrides, read_meta, read_state

        read_meta(args.name)  # not a policy zip: a clear error before any episode
        read_state(args.name)  # tensors that do not load safely: refused here too
        trained = env_overrides(args.name)  # the spaces it was trained with
        args.settings = [f"{k}={str(v).lower() if isinstance(v, bool) else v}"
                         for k, v in trained.items()] + args.settings
    elif args.name not in policies.POLICIES:
        raise InputError(f"unknown policy {args.name!r}; the baselines are: "
                         f"{', '.join(policies.POLICIES)}")
    if args.seed < 0:
        raise InputError("--seed must be 0 or more")
    if args.name != "always_go" and args.obs == "image" and not args.name.endswith(".zip"):
        raise InputError(f"policy {args.name} reads obstacle features; --obs image needs a "
                         "policy of your own (use ground_truth or tracks)")
    from paddysim.envs import family

    if family.parse(args.scenario) is None:
        load_scenario(args.scenario)  # a bad name or file fails here, before any episode
    config = env_config(args)
    modes = [args.obs]
    if not args.no_gap and args.obs != "image":
        modes = ["ground_truth", "tracks"]
    bar = None
    if not args.quiet and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=args.episodes * len(modes), unit="episode", file=sys.stderr)
    try:
        results = {mode: evaluate.evaluate_mode(args.name, mode, args.episodes, args.seed,
                                                config, bar.update if bar else None)
                   for mode in modes}
    finally:
        if bar is not None:
            bar.close()
    report = {"policy": args.name, "scenario": args.scenario, "episodes": args.episodes,
              "seeds": [args.seed, args.seed + args.episodes - 1], "obs": args.obs,
              "results": results, "perception_gap": evaluate.perception_gap(results),
              "detector": config["perception"]["detector"]["kind"]}
    print_table(report)
    if args.json_out:
        from pathlib import Path

        write_json_atomic(Path(args.json_out), report)
    return 0


def print_table(report: dict) -> None:
    def fmt(v, pattern="{:.3f}"):
        return "-" if v is None else pattern.format(v)

    print(f"{report['policy']} on {report['scenario']}, {report['episodes']} episodes "
          f"(seeds {report['seeds'][0]}..{report['seeds'][1]})")
    print(f"  {'obs':<13} {'collisions':>10} {'contact: stopped':>16} {'driving away':>12} "
          f"{'near miss':>9} {'finished':>8} {'time to finish s':>16} {'min gap m':>9} "
          f"{'moving m':>8}")
    for mode, r in report["results"].items():
        print(f"  {mode:<13} {fmt(r['collision_rate']):>10} "
              f"{fmt(r['contact_while_stopped_rate']):>16} "
              f"{fmt(r['contact_while_driving_away_rate']):>12} {fmt(r['near_miss_rate']):>9} "
              f"{fmt(r['finish_rate']):>8} {fmt(r['mean_time_to_finish_s'], '{:.1f}'):>16} "
              f"{fmt(r['mean_min_distance_m'], '{:.2f}'):>9} "
              f"{fmt(r['mean_min_distance_moving_m'], '{:.2f}'):>8}")
    print("  (rates per episode; contact: a person touched the machine standing still, or\n"
          "  behind its middle as it drove: no collision; near miss: closer than the near-miss\n"
          "  distance while moving, untouched; gaps between the bodies, each episode's least)")
    if report["perception_gap"] is not None:
        print(f"  perception gap (tracks - ground truth collision rate): "
              f"{report['perception_gap']:+.3f}  [detector: {report['detector']}]")
