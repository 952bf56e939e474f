"""Behaviour cloning before PPO (``train-policy --init-from BASELINE``).

PPO from random weights has to discover, from a -100 that arrives once per colliding
episode, that it must stop seconds before an unseen farmer; on two cores it does not in a
few hundred thousand steps. Cloning a baseline first starts PPO from a policy that already
stops: the actor is fitted to the baseline's actions (cross-entropy) and the critic to the
discounted returns of the baseline's own episodes (mean squared error), so that PPO's
first advantages are meaningful instead of a random critic's noise.

The baseline drives the same env (the same scenarios, observation mode and settings as
the training) on the training split's seeds; it reads the raw observation, the student
the observation as the policy file will see it (bound-scaled or not).
"""

from __future__ import annotations

import time

import numpy as np

from paddysim.rl.scaling import factors_for, scale


def collect(make_env, teacher: str, steps: int, seed: int, obs_scaling: str,
            gamma: float = 0.99) -> dict:
    """``steps`` agent steps of ``teacher`` (a baseline name) in ``make_env()`` (a raw
    PaddyAvoid env): observations (dict of (N, …) float32, as the student sees them), the
    teacher's actions (N,) int64 and discounted returns (N,) float32; episode seeds
    ``seed``, ``seed + 1``, …; a last unfinished episode is dropped."""
    from paddysim.envs import policies

    env = make_env()
    factors = factors_for(env.observation_space, obs_scaling)
    policy = policies.make(teacher, env)
    obs_rows: dict[str, list] = {k: [] for k in env.observation_space.spaces}
    actions, returns = [], []
    episodes = collisions = finished = 0
    while len(actions) < steps:
        obs, _ = env.reset(seed=seed + episodes)
        policy.reset()
        ep_obs, ep_act, ep_rew = [], [], []
        while True:
            a = int(np.asarray(policy(obs)).item())
            ep_obs.append(scale(obs, factors) if factors is not None else obs)
            ep_act.append(a)
            obs, r, term, trunc, info = env.step(a)
            ep_rew.append(r)
            if term or trunc:
                break
        episodes += 1
        collisions += int(info["collision"])
        finished += int(info["reached_goal"])
        # returns after the last step count as 0 (a truncation is not bootstrapped)
        g, ep_ret = 0.0, np.empty(len(ep_rew), np.float32)
        for i in range(len(ep_rew) - 1, -1, -1):
            g = ep_rew[i] + gamma * g
            ep_ret[i] = g
        for o in ep_obs:
            for k in obs_rows:
                obs_rows[k].append(o[k])
        actions += ep_act
        returns.append(ep_ret)
    env.close()
    return {"obs": {k: np.asarray(v, np.float32) for k, v in obs_rows.items()},
            "actions": np.asarray(actions, np.int64), "returns": np.concatenate(returns),
            "episodes": episodes, "collision_rate": collisions / episodes,
            "finish_rate": finished / episodes}


def pretrain(policy, data: dict, epochs: int = 10, lr: float = 1e-3, batch: int = 256,
             seed: int = 0) -> dict:
    """Fit ``policy`` (a stable-baselines3 actor-critic) to ``collect``'s data in place;
    returns the final epoch's action accuracy and the critic's R²."""
    import torch

    gen = torch.Generator().manual_seed(seed)
    obs = {k: torch.as_tensor(v) for k, v in data["obs"].items()}
    actions = torch.as_tensor(data["actions"])
    returns = torch.as_tensor(data["returns"])
    opt = torch.optim.Adam(policy.parameters(), lr=lr)
    n = len(actions)
    policy.set_training_mode(True)
    for _ in range(epochs):
        for idx in torch.randperm(n, generator=gen).split(batch):
            o = {k: v[idx] for k, v in obs.items()}
            values, log_prob, _ = policy.evaluate_actions(o, actions[idx])
            loss = -log_prob.mean() + 0.5 * ((values.flatten() - returns[idx]) ** 2).mean() \
                / max(float(returns.var()), 1e-6)
            opt.zero_grad()
            loss.backward()
            opt.step()
    policy.set_training_mode(False)
    with torch.no_grad():
        dist = policy.get_distribution(obs)
        pred = dist.distribution.probs.argmax(dim=1)
        values = policy.predict_values(obs).flatten()
    resid = float(((values - returns) ** 2).mean())
    return {"accuracy": round(float((pred == actions).float().mean()), 4),
            "value_r2": round(1.0 - resid / max(float(returns.var()), 1e-9), 4),
            "samples": int(n)}


def clone_into(policy, make_envs: list, teacher: str, steps: int, seed: int,
               obs_scaling: str) -> dict:
    """Clone ``teacher`` into ``policy`` in place: ``steps`` agent steps shared over the
    raw envs ``make_envs`` (one per scenario, each with its own seeds), then
    :func:`pretrain`. Returns the record ``train-policy`` writes as ``init.json``."""
    t0 = time.perf_counter()
    per = max(1, steps // len(make_envs))
    runs = [collect(make, teacher, per, seed * 100_000 + 50_000 + 10_000 * i, obs_scaling)
            for i, make in enumerate(make_envs)]
    data = {"obs": {k: np.concatenate([r["obs"][k] for r in runs]) for k in runs[0]["obs"]},
            "actions": np.concatenate([r["actions"] for r in runs]),
            "returns": np.concatenate([r["returns"] for r in runs])}
    fit = pretrain(policy, data, seed=seed)
    return {"from": teacher, "steps": int(len(data["actions"])),
            "episodes": sum(r["episodes"] for r in runs),
            "teacher_collision_rate": round(float(np.mean([r["collision_rate"] for r in runs])), 4),
            "teacher_finish_rate": round(float(np.mean([r["finish_rate"] for r in runs])), 4),
            **fit, "wall_s": round(time.perf_counter() - t0, 1)}
