"""PPO on PaddyAvoid-v0 (``paddysim train-policy``): checkpoints, resume, a learning curve.

One env per scenario in a ``DummyVecEnv`` (vector envs in subprocesses are slower on two
cores), each wrapped in a ``Monitor`` so finished episodes' returns are logged. The output
folder holds ``policy.zip`` (stable-baselines3's zip plus ``paddysim.json``),
``checkpoints/step_N.zip`` every ``checkpoint_every`` steps, ``episodes.csv`` (step,
return, length, collision, reached goal), ``learning_curve.png`` and ``train.json`` (steps,
wall time, settings). ``resume=True`` continues from the newest checkpoint's weights and
step count (the curve and csv carry on).
"""

from __future__ import annotations

import json
import time
import zipfile
from pathlib import Path

import numpy as np

from paddysim.rl.saved import META, apply_factors, observation_factors
from paddysim.util.fileio import write_json_atomic

NET_ARCH = [64, 64]
N_STEPS = 1024  # agent steps per rollout, over all envs


def _flat_scaled(env, obs_scaling: str):
    """``env`` (``obs_layout: flat``) with its vector bound-scaled as the dict layout's
    parts would be (into -1..1)."""
    import gymnasium as gym
    from gymnasium import spaces

    factors = observation_factors(env, obs_scaling)

    class FlatScaled(gym.ObservationWrapper):
        def __init__(self) -> None:
            super().__init__(env)
            self.observation_space = spaces.Box(-1.0, 1.0, env.observation_space.shape,
                                                np.float32)

        def observation(self, observation):
            return apply_factors(observation, factors)

    return FlatScaled()


def _make_env(scenario: str, obs: str, config: dict, obs_scaling: str):
    from paddysim.envs.paddy_avoid import PaddyAvoidEnv
    from paddysim.rl.scaling import ScaledObservation

    def thunk():
        env = PaddyAvoidEnv(config={**config, "scenario": scenario, "obs": obs})
        if obs_scaling == "none":
            return env
        if env.config["obs_layout"] == "flat":
            return _flat_scaled(env, obs_scaling)
        return ScaledObservation(env, obs_scaling)
    return thunk


def _latest(folder: Path) -> Path | None:
    found = sorted(folder.glob("step_*.zip"), key=lambda p: int(p.stem.split("_")[1]))
    return found[-1] if found else None


def _read_init(out: Path) -> dict | None:
    """The behaviour-cloning record of a run being resumed (``init.json``), if any."""
    path = out / "init.json"
    return json.loads(path.read_text()) if path.is_file() else None


def add_meta(path: Path, meta: dict) -> None:
    with zipfile.ZipFile(path, "a") as z:
        if META not in z.namelist():
            z.writestr(META, json.dumps(meta, indent=1))


def _running_mean(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``y`` averaged over windows of a twentieth of its length, against the window's last
    ``x``."""
    k = max(1, len(y) // 20)
    return x[k - 1:], np.convolve(y, np.ones(k) / k, mode="valid")


def plot_curve(csv: Path, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    fig, ax = plt.subplots(1, 3, figsize=(14, 3.5))
    if len(rows):
        done = rows[rows[:, 4] == 1]  # finished episodes: how fast (agent steps)
        if len(done):
            ax[2].plot(done[:, 0], done[:, 2], ".", alpha=0.3)
            ax[2].plot(*_running_mean(done[:, 0], done[:, 2]))
        ax[0].plot(rows[:, 0], rows[:, 1], ".", alpha=0.3)
        ax[0].plot(*_running_mean(rows[:, 0], rows[:, 1]))
        for col, label in ((3, "collision"), (4, "reached goal")):
            ax[1].plot(*_running_mean(rows[:, 0], rows[:, col]), label=label)
    ax[0].set_xlabel("agent steps")
    ax[0].set_ylabel("episode return")
    ax[1].set_xlabel("agent steps")
    ax[1].set_ylabel(f"share of episodes (running mean of {max(1, len(rows) // 20)})")
    ax[1].legend()
    ax[2].set_xlabel("agent steps")
    ax[2].set_ylabel("length of finished episodes (agent steps)")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def train(out: Path, scenarios: list[str], obs: str, steps: int, config: dict, seed: int = 0,
          checkpoint_every: int = 10_000, resume: bool = False, progress: bool = True,
          obs_scaling: str = "bounds", envs_per_scenario: int = 1,
          normalize_reward: bool = True, init_from: str | None = None,
          init_steps: int = 20_000, learning_rate: float = 3e-4) -> dict:
    """Train (or go on training) PPO; returns the ``train.json`` summary.

    ``obs_scaling="bounds"`` divides each feature by its space's bound
    (:mod:`paddysim.rl.scaling`; recorded in ``paddysim.json`` so evaluation scales the
    same way). ``normalize_reward`` divides rewards by a running estimate of the return's
    spread (stable-baselines3's ``VecNormalize``, training only: the -100 of a collision
    beside +1 per metre otherwise swamps the value loss). ``envs_per_scenario`` copies of
    each scenario's env step together (each with its own seed), so one rollout of
    ``n_steps`` samples more episodes. ``init_from`` (a baseline name) clones that
    baseline for ``init_steps`` agent steps before PPO starts (:mod:`paddysim.rl.bc`); its
    critic then learns raw returns, so rewards are not normalised in such a run."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    torch.set_num_threads(1)
    out.mkdir(parents=True, exist_ok=True)
    ckpt = out / "checkpoints"
    ckpt.mkdir(exist_ok=True)
    csv = out / "episodes.csv"
    if init_from is not None:
        normalize_reward = False
        if config.get("obs_layout", "dict") != "dict":
            raise ValueError("behaviour cloning (init_from) reads the dict layout")
    names = [s for s in scenarios for _ in range(envs_per_scenario)]
    venv = DummyVecEnv([_make_env(s, obs, config, obs_scaling) for s in names])
    venv.seed(seed)
    if normalize_reward:
        venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=0.99)
    meta = {"algo": "ppo", "net_arch": NET_ARCH, "obs": obs, "scenarios": scenarios,
            "config": config, "seed": seed, "obs_scaling": obs_scaling,
            "envs_per_scenario": envs_per_scenario, "normalize_reward": normalize_reward,
            "learning_rate": learning_rate}
    done_steps, prior_wall = 0, 0.0
    last = _latest(ckpt) if resume else None
    n_envs = len(names)
    from gymnasium import spaces

    kind = "MultiInputPolicy" if isinstance(venv.observation_space, spaces.Dict) \
        else "MlpPolicy"  # obs_layout: flat
    model = PPO(kind, venv, n_steps=max(64, N_STEPS // n_envs), batch_size=256,
                gamma=0.99, learning_rate=learning_rate, ent_coef=0.005, seed=seed, device="cpu",
                policy_kwargs={"net_arch": NET_ARCH}, verbose=0)
    from stable_baselines3.common.logger import Logger

    # the run's own curve is episodes.csv; without a logger of its own, learn() makes an
    # empty SB3-<time> folder in the system's temporary folder on every call
    model.set_logger(Logger(folder=None, output_formats=[]))
    if last is not None:
        with zipfile.ZipFile(last) as z:
            state = torch.load(__import__("io").BytesIO(z.read("policy.pth")),
                               map_location="cpu", weights_only=True)
        model.policy.load_state_dict(state)
        done_steps = int(last.stem.split("_")[1])
        model.num_timesteps = done_steps
        summary = out / "train.json"
        if summary.is_file():
            prior_wall = float(json.loads(summary.read_text()).get("wall_s", 0.0))
    else:
        if csv.exists():
            csv.unlink()
        if init_from is not None:
            from paddysim.rl.bc import clone_into

            meta["init"] = clone_into(model.policy,
                                      [_make_env(s, obs, config, "none") for s in scenarios],
                                      init_from, init_steps, seed, obs_scaling)
            write_json_atomic(out / "init.json", meta["init"])
    if not csv.exists():
        csv.write_text("step,return,length,collision,reached_goal\n")

    class Log(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.returns = np.zeros(n_envs)
            self.lengths = np.zeros(n_envs, int)
            self.bar = None
            self.next_ckpt = (done_steps // checkpoint_every + 1) * checkpoint_every

        def _on_training_start(self) -> None:
            if progress:
                from tqdm import tqdm

                self.bar = tqdm(total=done_steps + remaining, initial=done_steps,
                                unit="step", desc="ppo")

        def _on_step(self) -> bool:
            # the env's own rewards, not VecNormalize's scaled ones
            self.returns += venv.get_original_reward() if normalize_reward \
                else self.locals["rewards"]
            self.lengths += 1
            n = self.model.num_timesteps
            with csv.open("a") as fh:
                for i, d in enumerate(self.locals["dones"]):
                    if d:
                        info = self.locals["infos"][i]
                        fh.write(f"{n},{self.returns[i]:.3f},{self.lengths[i]},"
                                 f"{int(info.get('collision', False))},"
                                 f"{int(info.get('reached_goal', False))}\n")
                        self.returns[i], self.lengths[i] = 0.0, 0
            if self.bar is not None:
                self.bar.update(n_envs)
            if n >= self.next_ckpt:
                path = ckpt / f"step_{n}.zip"
                self.model.save(path)
                add_meta(path, meta)
                self.next_ckpt += checkpoint_every
            return True

        def _on_training_end(self) -> None:
            if self.bar is not None:
                self.bar.close()

    remaining = max(steps - done_steps, 0)
    t0 = time.perf_counter()
    if remaining:
        model.learn(total_timesteps=remaining, callback=Log(), reset_num_timesteps=False)
    wall = time.perf_counter() - t0 + prior_wall
    model.save(out / "policy.zip")
    add_meta(out / "policy.zip", meta)
    model.save(ckpt / f"step_{model.num_timesteps}.zip")
    add_meta(ckpt / f"step_{model.num_timesteps}.zip", meta)
    venv.close()
    plot_curve(csv, out / "learning_curve.png")
    rows = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    tail = rows[-50:] if len(rows) else rows
    summary = {"algo": "ppo", "obs": obs, "scenarios": scenarios,
               "obs_scaling": obs_scaling, "envs_per_scenario": envs_per_scenario,
               "normalize_reward": normalize_reward, "learning_rate": learning_rate,
               "init": meta.get("init") or _read_init(out),
               "steps": int(model.num_timesteps),
               "wall_s": round(wall, 1),
               "steps_per_s": round(model.num_timesteps / max(wall, 1e-9), 1),
               "episodes": int(len(rows)), "net_arch": NET_ARCH, "seed": seed,
               "last_50_episodes": {
                   "collision_rate": round(float(tail[:, 3].mean()), 3) if len(tail) else None,
                   "finish_rate": round(float(tail[:, 4].mean()), 3) if len(tail) else None,
                   "mean_return": round(float(tail[:, 1].mean()), 2) if len(tail) else None}}
    write_json_atomic(out / "train.json", summary)
    return summary
