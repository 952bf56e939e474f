"""`paddysim train-policy --algo ppo --obs pem|ground_truth --scenarios A,B --steps N --out
DIR [--resume] [--set KEY=VALUE]…`: train an avoidance policy (stable-baselines3, the
optional extra ``paddysim[rl]``); evaluate it with ``paddysim eval-policy DIR/policy.zip``.

``--set action=continuous_normalized --set obs_layout=flat`` trains on the spaces a learner
expects (a ``[-1, 1]`` action box, one observation vector); they are recorded in the
policy's ``paddysim.json`` and eval-policy sets them up again."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from perception.clitools import positive, seed
from perception.errors import InputError


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("train-policy", help="train an avoidance policy (PPO)")
    p.add_argument("--algo", choices=["ppo"], default="ppo")
    p.add_argument("--obs", choices=["pem", "ground_truth"], default="pem")
    p.add_argument("--scenarios", default="encounters:train",
                   help="comma-separated scenario names, files or families (one env each)")
    p.add_argument("--steps", type=positive(int), default=100_000, help="agent steps in all")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--seed", type=seed, default=0)
    p.add_argument("--checkpoint-every", type=positive(int), default=10_000)
    p.add_argument("--resume", action="store_true", help="go on from DIR's newest checkpoint")
    p.add_argument("--set", dest="settings", action="append", default=[], metavar="KEY=VALUE",
                   help="env setting, e.g. action=discrete, action=continuous_normalized, "
                        "obs_layout=flat or perception.pem=FILE")
    p.add_argument("--obs-scaling", choices=["bounds", "bounds_no_box", "bounds_positions",
                                             "none"], default="bounds",
                   help="bounds: each feature divided by its space's bound (into -1..1); "
                        "bounds_no_box: the same with the obstacles' image boxes zeroed; "
                        "bounds_positions: boxes and velocities zeroed")
    p.add_argument("--envs-per-scenario", type=positive(int), default=4,
                   help="env copies per scenario stepping together (own seeds)")
    p.add_argument("--no-reward-norm", action="store_true",
                   help="train on the raw rewards (default: VecNormalize's scaled returns)")
    p.add_argument("--init-from", default=None, metavar="BASELINE",
                   help="clone this baseline (e.g. stop_until_clear) before PPO: actor and "
                        "critic fitted to its episodes (rewards then stay unnormalised)")
    p.add_argument("--init-steps", type=positive(int), default=20_000,
                   help="agent steps of the baseline to clone (with --init-from)")
    p.add_argument("--lr", type=positive(float), default=3e-4, help="PPO's Adam learning rate")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from paddysim.envs import family
    from paddysim.envs.config import merge
    from paddysim.loop import pipeline
    from paddysim.scenario import load_scenario
    from paddysim.util.settings import parse_value

    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        raise InputError("train-policy needs stable-baselines3: pip install 'paddysim[rl]'"
                         ) from None
    if args.steps < 1 or args.checkpoint_every < 1:
        raise InputError("--steps and --checkpoint-every must be 1 or more")
    if args.init_from is not None:
        from paddysim.envs.policies import POLICIES

        if args.init_from not in POLICIES:
            raise InputError(f"--init-from {args.init_from!r}: choose a baseline: "
                             f"{', '.join(POLICIES)}")
        if args.init_steps < 100:
            raise InputError(f"--init-steps {args.init_steps}: give 100 or more")
    if not 0 < args.lr < 1:
        raise InputError(f"--lr {args.lr}: give a learning rate in 0..1")
    if not 1 <= args.envs_per_scenario <= 64:
        raise InputError(f"--envs-per-scenario {args.envs_per_scenario}: give 1..64")
    scenarios = [s.strip() for s in args.scenarios.split(",") if s.strip()]
    if not scenarios:
        raise InputError("--scenarios: give at least one scenario")
    for s in scenarios:
        if family.parse(s) is None:
            load_scenario(s)
    config = {"perception": {"pem": None}}
    for item in args.settings:
        key, sep, value = item.partition("=")
        if not sep:
            raise InputError(f"--set {item!r}: expected KEY=VALUE")
        key = key.strip()
        if key in ("obs", "scenario"):
            raise InputError(f"--set {key}: use --obs / --scenarios instead")
        if key.startswith("perception."):
            config["perception"][key.split(".", 1)[1]] = parse_value(value)
        else:
            full = merge(None)
            pipeline.set_dotted(full, key, parse_value(value))  # checks the key exists
            node, parts = config, key.split(".")
            for k in parts[:-1]:
                node = node.setdefault(k, {})
            node[parts[-1]] = parse_value(value)
    checked = merge(config, scenario=scenarios[0], obs=args.obs)  # fails before training
    if args.init_from is not None and checked["obs_layout"] != "dict":
        raise InputError(f"--init-from {args.init_from}: behaviour cloning reads the dict "
                         "observation; drop --set obs_layout=flat")
    from paddysim.rl.train import train

    summary = train(Path(args.out), scenarios, args.obs, args.steps, config, args.seed,
                    args.checkpoint_every, args.resume,
                    progress=not args.quiet and sys.stderr.isatty(),
                    obs_scaling=args.obs_scaling, envs_per_scenario=args.envs_per_scenario,
                    normalize_reward=not args.no_reward_norm, init_from=args.init_from,
                    init_steps=args.init_steps, learning_rate=args.lr)
    print(f"{summary['steps']} steps in {summary['wall_s']} s ({summary['steps_per_s']} "
          f"steps/s), {summary['episodes']} episodes; last 50: {summary['last_50_episodes']}")
    print(f"policy: {Path(args.out) / 'policy.zip'}  curve: "
          f"{Path(args.out) / 'learning_curve.png'}")
    return 0
