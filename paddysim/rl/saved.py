"""A trained policy file (``policy.zip``) as an evaluable policy, without unpickling.

The zip is stable-baselines3's own (``PPO.load`` reads it) plus ``paddysim.json`` (the
architecture and the observation mode it was trained on). Loading here reads only
``paddysim.json`` and ``policy.pth`` (``torch.load(weights_only=True)``) and rebuilds the
network from the env's spaces, so a policy file from elsewhere cannot run code.
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np

from paddysim.envs.policies import Policy
from paddysim.rl.scaling import SCALINGS, factors_for, scale
from perception.errors import InputError

META = "paddysim.json"


def read_meta(path: str | Path) -> dict:
    """The ``paddysim.json`` of a policy zip (InputError naming the file otherwise)."""
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as z:
            meta = json.loads(z.read(META))
            z.getinfo("policy.pth")
    except FileNotFoundError:
        raise InputError(f"{path}: no such policy file") from None
    except zipfile.BadZipFile:
        raise InputError(f"{path}: not a policy zip (not a zip file)") from None
    except KeyError as err:
        raise InputError(f"{path}: not a paddysim policy zip (no {err.args[0]} inside; "
                         "train one with `paddysim train-policy`)") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise InputError(f"{path}: {META} is not JSON ({err})") from None
    for key in ("algo", "net_arch", "obs"):
        if key not in meta:
            raise InputError(f"{path}: {META} lacks field {key}")
    return meta


ENV_KEYS = ("action", "memory")  # env settings a trained policy's spaces depend on


def env_overrides(path: str | Path) -> dict:
    """The env settings (``action``, ``memory``) the policy in ``path`` was trained with."""
    config = read_meta(path).get("config", {})
    return {k: config[k] for k in ENV_KEYS if k in config}


class SavedPolicy(Policy):
    """A trained actor-critic acting deterministically on the env's observation."""

    def __init__(self, env, path: str | Path) -> None:
        super().__init__(env)
        try:
            import torch
            from stable_baselines3.common.policies import MultiInputActorCriticPolicy
        except ImportError:
            raise InputError("a trained policy needs stable-baselines3: pip install "
                             "'paddysim[rl]'") from None
        base = getattr(env, "unwrapped", env)
        meta = read_meta(path)
        with zipfile.ZipFile(path) as z:
            state = torch.load(io.BytesIO(z.read("policy.pth")), map_location="cpu",
                               weights_only=True)
        self.net = MultiInputActorCriticPolicy(base.observation_space, base.action_space,
                                               lambda _: 0.0, net_arch=meta["net_arch"])
        try:
            self.net.load_state_dict(state)
        except RuntimeError as err:
            raise InputError(f"{path}: its weights do not fit this env's spaces "
                             f"({str(err).splitlines()[0]})") from None
        self.net.set_training_mode(False)
        self.meta = meta
        scaling = meta.get("obs_scaling", "none")  # files from before scaling have none
        if scaling not in SCALINGS:
            raise InputError(f"{path}: {META} field obs_scaling {scaling!r} is not one of "
                             f"{', '.join(SCALINGS)}")
        self._factors = factors_for(base.observation_space, scaling)

    def __call__(self, obs):
        if self._factors is not None:
            obs = scale(obs, self._factors)
        action, _ = self.net.predict(obs, deterministic=True)
        return np.asarray(action)


def is_policy_file(name: str) -> bool:
    return name.endswith(".zip") or Path(name).is_file()
