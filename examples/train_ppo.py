"""Train a PPO avoidance policy on PaddyAvoid-v0 and compare it with the baselines.

Not part of CI. Needs stable-baselines3, an optional extra that paddysim does not install:

    .venv/bin/pip install "stable-baselines3>=2.3"
    .venv/bin/python examples/train_ppo.py --scenario head_on_approach --steps 200000

What it does:
1. builds 2 envs in an ``AsyncVectorEnv``-style SB3 ``SubprocVecEnv`` (one per core) with
   ``obs="ground_truth"`` (fast: no rendering) and the continuous action (target speed,
   lateral offset); the Dict observation goes through ``MultiInputPolicy``;
2. trains PPO for ``--steps`` agent steps (10 Hz: 200,000 steps are about 5.5 h of
   simulated driving, well under an hour of wall time at ~2,000 steps/s per env);
3. scores the trained policy over ``--episodes`` seeds with obs="ground_truth" and with
   obs="tracks" (the same seeds), i.e. its own perception gap, beside ``stop_if_in_path``;
4. saves the model to ``--out`` (a zip file, SB3's format).

Because the observation layout is the same for ground truth and tracks, a policy trained
on ground truth runs unchanged on deep SORT's output — that is the point of the gap.
"""

from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="head_on_approach")
    p.add_argument("--steps", type=int, default=200_000, help="training agent steps")
    p.add_argument("--episodes", type=int, default=20, help="evaluation episodes per mode")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="ppo_paddy_avoid.zip")
    args = p.parse_args(argv)
    try:
        from stable_baselines3 import PPO
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import SubprocVecEnv
    except ImportError:
        print("this example needs stable-baselines3: pip install 'stable-baselines3>=2.3'",
              file=sys.stderr)
        return 2

    import paddysim  # noqa: F401  registers paddysim/PaddyAvoid-v0
    from paddysim.envs import evaluate, policies
    from paddysim.envs.paddy_avoid import PaddyAvoidEnv

    env_kwargs = {"scenario": args.scenario, "obs": "ground_truth"}
    # "module:id" makes each worker process import paddysim (which registers the id)
    venv = make_vec_env("paddysim:paddysim/PaddyAvoid-v0", n_envs=2, seed=args.seed,
                        env_kwargs=env_kwargs, vec_env_cls=SubprocVecEnv)
    model = PPO("MultiInputPolicy", venv, n_steps=1024, batch_size=256, gamma=0.995,
                seed=args.seed, verbose=1)
    model.learn(total_timesteps=args.steps)
    model.save(args.out)
    venv.close()

    class Trained(policies.Policy):
        def __call__(self, obs):
            action, _ = model.predict(obs, deterministic=True)
            return action

    first = args.seed + 10_000  # seeds the training never reset to
    for mode in ("ground_truth", "tracks"):
        env = PaddyAvoidEnv(scenario=args.scenario, obs=mode)
        for name, policy in (("ppo", Trained(env)),
                             ("stop_if_in_path", policies.make("stop_if_in_path", env))):
            runs = [evaluate.run_episode(env, policy, first + i) for i in range(args.episodes)]
            s = evaluate.summarize(runs, env.config["reward"]["near_miss_distance"])
            print(f"{mode:>12} {name:>16}: collision rate {s['collision_rate']:.3f}, "
                  f"finish rate {s['finish_rate']:.3f}, "
                  f"time to finish {s['mean_time_to_finish_s']} s")
        env.close()
    print(f"model saved to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
