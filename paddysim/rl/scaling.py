"""Observation scaling for learned policies: each feature divided by its space's bound.

The feature observation mixes metres (up to 100), m/s (up to 20), seconds (up to 30) and
0/1 flags. A network sees them on one scale when each is divided by the larger of its
space's |low| and |high| (``bounds`` scaling): every feature then lies in -1..1. The
factors come from the env's observation space alone, so training and evaluation compute
the same ones, and nothing beside the weights has to be saved.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

SCALINGS = ("none", "bounds", "bounds_no_box", "bounds_positions")
#: columns of an obstacle row (observation.py): its relative velocity vx, vy and its image
#: box x1, y1, x2, y2
VELOCITY_COLUMNS, BOX_COLUMNS = slice(5, 7), slice(7, 11)


def bound_factors(space: spaces.Dict, drop_box: bool = False,
                  drop_velocity: bool = False) -> dict[str, np.ndarray]:
    """Per key, the float32 factors (same shape as the key's Box) that map it into -1..1;
    ``drop_box`` zeroes the obstacles' image-box columns (``bounds_no_box``: a policy that
    must not read box size, which the perception error model does not reproduce near the
    camera, where the detector's boxes are cut or smaller than the projected cylinder);
    ``drop_velocity`` zeroes the relative velocity too (``bounds_positions``: the tracks'
    smoothed velocities differ between the model and deep SORT by up to 1 m/s)."""
    out = {}
    for key, box in space.spaces.items():
        bound = np.maximum(np.abs(box.low), np.abs(box.high)).astype(np.float32)
        out[key] = np.where(bound > 0, 1.0 / np.where(bound > 0, bound, 1.0), 1.0
                            ).astype(np.float32)
    if drop_box and "obstacles" in out:
        out["obstacles"][..., BOX_COLUMNS] = 0.0
    if drop_velocity and "obstacles" in out:
        out["obstacles"][..., VELOCITY_COLUMNS] = 0.0
    return out


def factors_for(space: spaces.Dict, scaling: str) -> dict[str, np.ndarray] | None:
    """The factors of a named scaling (None for ``none``)."""
    if scaling == "none":
        return None
    return bound_factors(space, drop_box=scaling in ("bounds_no_box", "bounds_positions"),
                         drop_velocity=scaling == "bounds_positions")


def scale(obs: dict, factors: dict[str, np.ndarray]) -> dict:
    """``obs`` with each key multiplied by its factors (float32)."""
    return {k: np.asarray(v, np.float32) * factors[k] for k, v in obs.items()}


class ScaledObservation(gym.ObservationWrapper):
    """An env whose feature observations are bound-scaled (see the module docstring)."""

    def __init__(self, env: gym.Env, scaling: str = "bounds") -> None:
        super().__init__(env)
        space = env.observation_space
        if not isinstance(space, spaces.Dict):
            raise ValueError("bounds scaling needs a feature (Dict) observation")
        self.factors = factors_for(space, scaling)
        self.observation_space = spaces.Dict({
            k: spaces.Box(-1.0, 1.0, box.shape, np.float32) for k, box in space.spaces.items()})

    def observation(self, observation: dict) -> dict:
        return scale(observation, self.factors)
