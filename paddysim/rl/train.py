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

from paddysim.fileio import write_json_atomic
from paddysim.rl.saved import META

NET_ARCH = [64, 64]


def _make_env(scenario: str, obs: str, config: dict, seed: int):
    from paddysim.envs.paddy_avoid import PaddyAvoidEnv

    def thunk():
        return PaddyAvoidEnv(config={**config, "scenario": scenario, "obs": obs})
    return thunk


def _latest(folder: Path) -> Path | None:
    found = sorted(folder.glob("step_*.zip"), key=lambda p: int(p.stem.split("_")[1]))
    return found[-1] if found else None


def add_meta(path: Path, meta: dict) -> None:
    with zipfile.ZipFile(path, "a") as z:
        if META not in z.namelist():
            z.writestr(META, json.dumps(meta, indent=1))


def plot_curve(csv: Path, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
    if len(rows):
        k = max(1, len(rows) // 20)
        smooth = np.convolve(rows[:, 1], np.ones(k) / k, mode="valid")
        ax[0].plot(rows[:, 0], rows[:, 1], ".", alpha=0.3)
        ax[0].plot(rows[k - 1:, 0], smooth)
        for col, label in ((3, "collision"), (4, "reached goal")):
            ax[1].plot(rows[k - 1:, 0], np.convolve(rows[:, col], np.ones(k) / k, "valid"),
                       label=label)
    ax[0].set_xlabel("agent steps")
    ax[0].set_ylabel("episode return")
    ax[1].set_xlabel("agent steps")
    ax[1].set_ylabel(f"share of episodes (running mean of {max(1, len(rows) // 20)})")
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def train(out: Path, scenarios: list[str], obs: str, steps: int, config: dict, seed: int = 0,
          checkpoint_every: int = 10_000, resume: bool = False, progress: bool = True) -> dict:
    """Train (or go on training) PPO; returns the ``train.json`` summary."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv

    torch.set_num_threads(1)
    out.mkdir(parents=True, exist_ok=True)
    ckpt = out / "checkpoints"
    ckpt.mkdir(exist_ok=True)
    csv = out / "episodes.csv"
    venv = DummyVecEnv([_make_env(s, obs, config, seed) for s in scenarios])
    venv.seed(seed)
    meta = {"algo": "ppo", "net_arch": NET_ARCH, "obs": obs, "scenarios": scenarios,
            "config": config, "seed": seed}
    done_steps, prior_wall = 0, 0.0
    last = _latest(ckpt) if resume else None
    model = PPO("MultiInputPolicy", venv, n_steps=1024, batch_size=256, gamma=0.99,
                learning_rate=3e-4, ent_coef=0.005, seed=seed, device="cpu",
                policy_kwargs={"net_arch": NET_ARCH}, verbose=0)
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
    elif csv.exists():
        csv.unlink()
    if not csv.exists():
        csv.write_text("step,return,length,collision,reached_goal\n")

    class Log(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.returns = np.zeros(len(scenarios))
            self.lengths = np.zeros(len(scenarios), int)
            self.bar = None
            self.next_ckpt = (done_steps // checkpoint_every + 1) * checkpoint_every

        def _on_training_start(self) -> None:
            if progress:
                from tqdm import tqdm

                self.bar = tqdm(total=done_steps + remaining, initial=done_steps,
                                unit="step", desc="ppo")

        def _on_step(self) -> bool:
            self.returns += self.locals["rewards"]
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
                self.bar.update(len(scenarios))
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
    summary = {"algo": "ppo", "obs": obs, "scenarios": scenarios, "steps": int(model.num_timesteps),
               "wall_s": round(wall, 1), "steps_per_s": round(model.num_timesteps / max(wall, 1e-9), 1),
               "episodes": int(len(rows)), "net_arch": NET_ARCH, "seed": seed,
               "last_50_episodes": {
                   "collision_rate": round(float(tail[:, 3].mean()), 3) if len(tail) else None,
                   "finish_rate": round(float(tail[:, 4].mean()), 3) if len(tail) else None,
                   "mean_return": round(float(tail[:, 1].mean()), 2) if len(tail) else None}}
    write_json_atomic(out / "train.json", summary)
    return summary
