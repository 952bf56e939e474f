"""A trained policy file (``policy.zip``) as an evaluable policy, without unpickling.

The zip is stable-baselines3's own (``PPO.load`` reads it) plus ``paddysim.json`` (the
architecture, the observation mode it was trained on and the env settings its spaces
depend on: ``action``, ``memory``, ``obs_layout``). Loading here reads only
``paddysim.json`` and ``policy.pth`` (``torch.load(weights_only=True)``) and rebuilds the
network from the env's spaces, so a policy file from elsewhere cannot run code.
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np

from paddysim.envs.observation import OBSERVATIONS
from paddysim.envs.policies import Policy
from paddysim.rl.scaling import SCALINGS, factors_for, scale
from perception.errors import InputError

META = "paddysim.json"
STATE = "policy.pth"
MAX_META_BYTES = 1 << 20  # 1 MiB
MAX_STATE_BYTES = 256 << 20  # 256 MiB: a policy network of this testbed is a few 100 kB
ALGOS = ("ppo",)
OBS_MODES = tuple(OBSERVATIONS)


def _member(z: zipfile.ZipFile, path: Path, name: str, limit: int) -> bytes:
    """The bytes of ``name`` inside the zip, refusing a member over ``limit`` bytes."""
    try:
        info = z.getinfo(name)
    except KeyError:
        raise InputError(f"{path}: not a paddysim policy zip (no {name} inside; train one "
                         "with `paddysim train-policy`)") from None
    if info.file_size > limit:
        raise InputError(f"{path}: {name} holds {info.file_size} bytes; at most {limit} are "
                         "read")
    try:
        return z.read(info)
    except (zipfile.BadZipFile, OSError, RuntimeError, NotImplementedError, ValueError,
            EOFError) as err:  # a bad CRC, an encrypted or unknown-method member, truncation
        raise InputError(f"{path}: {name} cannot be read from the zip ({err})") from None


def _open(path: Path) -> zipfile.ZipFile:
    try:
        return zipfile.ZipFile(path)
    except FileNotFoundError:
        raise InputError(f"{path}: no such policy file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a folder; give its policy.zip") from None
    except (zipfile.BadZipFile, EOFError, ValueError, OSError):
        raise InputError(f"{path}: not a policy zip (not a zip file)") from None


def _check_net_arch(path: Path, arch: object) -> None:
    def layers(v: object) -> bool:
        return isinstance(v, list) and all(isinstance(n, int) and not isinstance(n, bool)
                                           and 1 <= n <= 4096 for n in v)

    ok = layers(arch) or (isinstance(arch, dict) and set(arch) <= {"pi", "vf"} and arch
                          and all(layers(v) for v in arch.values()))
    if not ok:
        raise InputError(f"{path}: {META} field net_arch is {arch!r:.80}; expected a list of "
                         "layer widths (integers 1 to 4096), or {pi: [...], vf: [...]}")


def read_meta(path: str | Path) -> dict:
    """The ``paddysim.json`` of a policy zip, checked: ``algo`` (``ppo``), ``net_arch``
    (layer widths), ``obs`` (an observation mode), optional ``config`` (a mapping) and
    ``obs_scaling`` (one of :data:`paddysim.rl.scaling.SCALINGS`). InputError naming the
    file and field otherwise; the zip must also hold ``policy.pth``."""
    path = Path(path)
    with _open(path) as z:
        raw = _member(z, path, META, MAX_META_BYTES)
        if STATE not in z.namelist():
            raise InputError(f"{path}: not a paddysim policy zip (no {STATE} inside; train "
                             "one with `paddysim train-policy`)")
    try:
        meta = json.loads(raw.decode("utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError, ValueError) as err:
        reason = "nested too deeply" if isinstance(err, RecursionError) else err
        raise InputError(f"{path}: {META} is not JSON ({reason})") from None
    if not isinstance(meta, dict):
        raise InputError(f"{path}: {META} is a JSON {type(meta).__name__}, not an object")
    for key in ("algo", "net_arch", "obs"):
        if key not in meta:
            raise InputError(f"{path}: {META} lacks field {key}")
    if meta["algo"] not in ALGOS:
        raise InputError(f"{path}: {META} field algo is {meta['algo']!r:.60}; this paddysim "
                         f"runs {', '.join(ALGOS)}")
    _check_net_arch(path, meta["net_arch"])
    if meta["obs"] not in OBS_MODES:
        raise InputError(f"{path}: {META} field obs is {meta['obs']!r:.60}; expected one of "
                         f"{', '.join(OBS_MODES)}")
    if not isinstance(meta.get("config", {}), dict):
        raise InputError(f"{path}: {META} field config is {meta['config']!r:.60}; expected a "
                         "mapping of env settings")
    scaling = meta.get("obs_scaling", "none")  # files from before scaling have none
    if scaling not in SCALINGS:
        raise InputError(f"{path}: {META} field obs_scaling {scaling!r:.60} is not one of "
                         f"{', '.join(SCALINGS)}")
    return meta


def read_state(path: str | Path) -> dict:
    """The network's tensors (``policy.pth``) of a policy zip, read with
    ``torch.load(weights_only=True)``: a pickle that would run code, or anything but a
    mapping of names to tensors, is an InputError naming the file (nothing runs)."""
    import torch

    path = Path(path)
    with _open(path) as z:
        raw = _member(z, path, STATE, MAX_STATE_BYTES)
    try:
        state = torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - torch raises many types for a foreign pickle
        first = str(err).strip().splitlines()[0][:200] if str(err).strip() else \
            type(err).__name__
        if "weights only load failed" in first.lower():  # not torch's advice to disable safety
            first = "it holds objects other than plain tensors"
        raise InputError(f"{path}: {STATE} is not plain tensors that load safely (refused, "
                         f"nothing was run: {first})") from None
    if not isinstance(state, dict) or not all(isinstance(k, str) and isinstance(v, torch.Tensor)
                                              for k, v in state.items()):
        raise InputError(f"{path}: {STATE} is not a mapping of names to tensors")
    return state


ENV_KEYS = ("action", "memory", "obs_layout")  # env settings a policy's spaces depend on


def env_overrides(path: str | Path) -> dict:
    """The env settings (``action``, ``memory``, ``obs_layout``) the policy in ``path`` was
    trained with (those it does not record were the defaults)."""
    config = read_meta(path).get("config", {})
    return {k: config[k] for k in ENV_KEYS if k in config}


def observation_factors(env, scaling: str) -> dict[str, np.ndarray] | np.ndarray | None:
    """The scaling factors of ``env``'s observation (None for ``none``): per key for the
    dict layout, one float32 vector (N,) for ``obs_layout: flat`` (the dict's factors
    flattened in the same order as the observation)."""
    from gymnasium import spaces

    from paddysim.envs.observation import flatten

    base = getattr(env, "unwrapped", env)
    if isinstance(base.observation_space, spaces.Dict):
        return factors_for(base.observation_space, scaling)
    factors = factors_for(base.observation_type.dict_space(), scaling)
    return None if factors is None else flatten(factors)


def apply_factors(obs, factors):
    """``obs`` (a dict or a flat vector) times ``factors`` of :func:`observation_factors`."""
    if isinstance(factors, dict):
        return scale(obs, factors)
    return np.asarray(obs, np.float32) * factors


class SavedPolicy(Policy):
    """A trained actor-critic acting deterministically on the env's observation."""

    def __init__(self, env, path: str | Path) -> None:
        super().__init__(env)
        try:
            from gymnasium import spaces
            from stable_baselines3.common.policies import (
                ActorCriticPolicy,
                MultiInputActorCriticPolicy,
            )
        except ImportError:
            raise InputError("a trained policy needs stable-baselines3: pip install "
                             "'paddysim[rl]'") from None
        base = getattr(env, "unwrapped", env)
        meta = read_meta(path)
        state = read_state(path)
        net = MultiInputActorCriticPolicy if isinstance(base.observation_space, spaces.Dict) \
            else ActorCriticPolicy  # obs_layout: flat
        self.net = net(base.observation_space, base.action_space, lambda _: 0.0,
                       net_arch=meta["net_arch"])
        try:
            self.net.load_state_dict(state)
        except (RuntimeError, ValueError, KeyError) as err:
            raise InputError(f"{path}: its weights do not fit this env's spaces "
                             f"({str(err).splitlines()[0]})") from None
        self.net.set_training_mode(False)
        self.meta = meta
        scaling = meta.get("obs_scaling", "none")
        self._factors = observation_factors(base, scaling)

    def __call__(self, obs):
        if self._factors is not None:
            obs = apply_factors(obs, self._factors)
        action, _ = self.net.predict(obs, deterministic=True)
        return np.asarray(action)


def is_policy_file(name: str) -> bool:
    return name.endswith(".zip") or Path(name).is_file()
