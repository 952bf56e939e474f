"""The ``memory`` observation (env setting ``memory: true``): what the blind zone hides.

A feature observation is one frame: an obstacle that walked into the camera's blind zone
is simply absent, and a policy without memory drives on into it. With ``memory: true``
the observation dict gains ``memory`` (5,) float32, kept by the same blind-zone memory as
the ``stop_until_clear`` baseline (:class:`paddysim.envs.policies.StopUntilClear`), fed
with the obstacle rows the policy sees (so it is perception's, never the simulator's):

  0 a ghost is held (1/0): something entered the blind zone in the lane and was not seen
    leaving · 1 x ahead · 2 y left (m, machine frame) of the nearest ghost (0 without one)
  · 3 its age (s, up to 30) · 4 seconds since an obstacle last blocked the lane (the
    baseline's stop rule; up to 10)
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from paddysim.envs.geometry import FRONT

SIZE = 5
LOW = np.array([0.0, -10.0, -10.0, 0.0, 0.0], np.float32)
HIGH = np.array([1.0, 10.0, 10.0, 30.0, 10.0], np.float32)


def space() -> spaces.Box:
    return spaces.Box(LOW, HIGH, dtype=np.float32)


class BlindZoneMemory:
    """Per-episode memory for an env; ``update(obs)`` once per step, after observing."""

    def __init__(self, env) -> None:
        from paddysim.envs.policies import StopUntilClear

        self._policy = StopUntilClear(env)

    def reset(self) -> None:
        self._policy.reset()

    def update(self, obs: dict) -> np.ndarray:
        """The ``memory`` vector (5,) for the feature observation ``obs``."""
        p = self._policy
        p.speed(obs)
        out = np.zeros(SIZE, np.float32)
        ghosts = p.ghosts()
        if ghosts:
            g = min(ghosts, key=lambda g: abs(g[0] - FRONT) + abs(g[1]))
            out[:4] = (1.0, g[0], g[1], g[4])
        clear = p.clear_for
        out[4] = 10.0 if not np.isfinite(clear) else clear
        return np.clip(out, LOW, HIGH)
