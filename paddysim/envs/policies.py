"""Baseline policies for PaddyAvoid: ``always_go``, ``stop_if_in_path``, ``slow_down_by_ttc``,
``stop_until_clear``.

A policy is a callable ``obs -> action`` with a ``reset()``; it reads only the observation
(the ``obstacles`` / ``machine`` features), never ``info``, so the same policy runs on
ground truth and on deep SORT's tracks and the difference is perception's alone. Build one
with :func:`make` for an env: it answers in the env's action space (continuous speed and
zero offset, or discrete go / slow / stop).

- ``always_go``: cruise speed whatever it sees.
- ``stop_if_in_path``: stop while any obstacle is in the machine's lane, from just behind
  its rear to ``stop_distance`` m ahead of its front; go again ``resume_delay`` s after the
  lane is clear.
- ``slow_down_by_ttc``: for each obstacle ahead whose time in the lane overlaps the time
  the machine takes to pass it (constant velocities), the time to collision (when the
  machine's front reaches it, or when it enters the lane if later);
  full speed above ``ttc_slow`` s, stop below ``ttc_stop`` s (or closer than ``min_gap`` m),
  linear in between.
- ``stop_until_clear``: ``stop_if_in_path`` that remembers an obstacle that entered the
  camera's blind zone and holds until it is seen leaving (see :class:`StopUntilClear`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from paddysim.envs.geometry import FRONT, HALF_WIDTH, REAR
from perception.errors import InputError

LANE = HALF_WIDTH + 0.45 + 0.3  # m: half width + a farmer's radius + a margin
BUFFALO_LANE = HALF_WIDTH + 1.3 + 0.2  # m: half width + a buffalo's radius + the safety radius


class Policy:
    """Base: ``speed(obs)`` in m/s → the env's action."""

    def __init__(self, env) -> None:
        base = getattr(env, "unwrapped", env)
        self.cruise = float(base.cruise_speed)
        self.dt = float(base.dt)
        self.discrete = base.config["action"] == "discrete"
        self.slow = self.cruise * float(base.config["slow_fraction"])

    def reset(self) -> None:
        """Forget any state at the start of an episode."""

    def speed(self, obs) -> float:
        raise NotImplementedError

    def __call__(self, obs):
        v = self.speed(obs)
        if self.discrete:
            if v >= 0.5 * (self.cruise + self.slow):
                return 0
            return 1 if v > 0.5 * self.slow else 2
        return np.array([v, 0.0], np.float32)


def _present(obs) -> np.ndarray:
    o = obs["obstacles"]
    return o[o[:, 0] > 0.5]


class AlwaysGo(Policy):
    def speed(self, obs) -> float:
        return self.cruise


class StopIfInPath(Policy):
    def __init__(self, env, stop_distance: float = 6.0, resume_delay: float = 1.0,
                 lane: float = LANE) -> None:
        super().__init__(env)
        self.stop_distance, self.resume_delay, self.lane = stop_distance, resume_delay, lane
        self._clear_for = np.inf

    def reset(self) -> None:
        self._clear_for = np.inf

    @property
    def clear_for(self) -> float:
        """Seconds since an obstacle last blocked the lane (inf: not yet this episode)."""
        return self._clear_for

    def lanes(self, o: np.ndarray) -> np.ndarray | float:
        """The half width (m) of the lane that each row of ``o`` blocks."""
        return self.lane

    def speed(self, obs) -> float:
        o = _present(obs)
        x, y = o[:, 3], o[:, 4]
        blocked = np.any((np.abs(y) < self.lanes(o)) & (x > REAR - 0.6)
                         & (x < FRONT + self.stop_distance))
        self._clear_for = 0.0 if blocked else self._clear_for + self.dt
        return self.cruise if self._clear_for >= self.resume_delay else 0.0


class SlowDownByTtc(Policy):
    def __init__(self, env, ttc_stop: float = 2.5, ttc_slow: float = 8.0,
                 min_gap: float = 1.0, lane: float = LANE) -> None:
        super().__init__(env)
        self.ttc_stop, self.ttc_slow, self.min_gap, self.lane = ttc_stop, ttc_slow, min_gap, lane

    def ttc(self, obs) -> float:
        """The smallest time to collision (s) over the obstacles ahead; 0 when one is
        closer than ``min_gap`` (or under the machine), inf when none is closing."""
        o = _present(obs)
        best = np.inf
        for x, y, vx, vy in o[:, 3:7]:
            if x < REAR - 0.6:
                continue  # behind the machine
            gap = x - FRONT
            if gap < self.min_gap:
                if abs(y) < self.lane:
                    return 0.0
                continue
            closing = -vx  # relative velocity: negative vx approaches
            if closing <= 0.05:
                continue
            # the machine spans the obstacle's x from t_a to t_l; the obstacle is in the
            # lane from t_in to t_out: a collision needs the two to overlap
            t_a, t_l = gap / closing, (x - REAR) / closing
            if abs(vy) < 1e-3:
                t_in, t_out = (0.0, np.inf) if abs(y) < self.lane else (np.inf, -np.inf)
            else:
                t1, t2 = (-self.lane - y) / vy, (self.lane - y) / vy
                t_in, t_out = max(min(t1, t2), 0.0), max(t1, t2)
            if t_in <= t_l and t_out >= t_a:
                best = min(best, max(t_a, t_in))
        return best

    def speed(self, obs) -> float:
        ttc = self.ttc(obs)
        share = (ttc - self.ttc_stop) / (self.ttc_slow - self.ttc_stop)
        return self.cruise * float(np.clip(share, 0.0, 1.0)) if np.isfinite(ttc) \
            else self.cruise


class StopUntilClear(StopIfInPath):
    """``stop_if_in_path`` with a memory of the blind zone.

    The policy keeps its own light tracks of what it sees: each step an observed obstacle is
    matched to the nearest remembered one (within ``match_radius`` m of its predicted
    position) and its absolute velocity (machine frame, m/s, the machine's own motion taken
    out) is smoothed with time constant ``tau`` s — deep SORT's frame-to-frame velocities
    are too noisy to dead-reckon with. Positions from a box cut by the image's bottom edge
    (its bottom at ``bottom_edge`` of the height or lower) or with no box are not trusted:
    they stick at the edge's ground distance while the object walks on.

    The lane is class-aware: ``lane`` m for a person, ``buffalo_lane`` m for a water buffalo
    (its body reaches ~1.3 m from its centre: the memoryless rule's farmer-sized lane lets
    the machine drive into a buffalo standing beside it).

    A remembered obstacle in the zone (its lane, from ``REAR - 0.6`` to ``near`` m ahead of
    the front) that is not seen again, or is seen only through a cut box, becomes a *ghost*
    at its last position moving with its smoothed velocity. The machine holds while a ghost
    is in the zone and for ``margin`` s after it has left it by dead reckoning. A ghost ends
    then, when a trusted observation lies within ``match_radius`` m of it (seen again: the
    ordinary rule takes over), or after ``max_hold`` s, so the machine always drives on.
    """

    def __init__(self, env, stop_distance: float = 6.0, resume_delay: float = 1.0,
                 lane: float = LANE, near: float = 2.5, match_radius: float = 1.0,
                 max_hold: float = 20.0, margin: float = 2.0, tau: float = 1.0,
                 bottom_edge: float = 0.98, max_speed: float = 1.5,
                 buffalo_lane: float = BUFFALO_LANE) -> None:
        super().__init__(env, stop_distance, resume_delay, lane)
        self.buffalo_lane = buffalo_lane
        self.near, self.match_radius, self.max_hold = near, match_radius, max_hold
        self.margin, self.tau, self.bottom_edge = margin, tau, bottom_edge
        self.max_speed = max_speed
        # remembered: [x, y, vx, vy, lane] (m, m/s absolute, m),
        # ghosts: [x, y, vx, vy, age s, out of the zone for s, lane m]
        self._memory: list[list[float]] = []
        self._ghosts: list[list[float]] = []

    def reset(self) -> None:
        super().reset()
        self._memory, self._ghosts = [], []

    def lanes(self, o: np.ndarray) -> np.ndarray:
        return np.where(o[:, 2] > 0.5, self.buffalo_lane, self.lane)

    def _in_zone(self, x: float, y: float, lane: float) -> bool:
        return abs(y) < lane and REAR - 0.6 < x < FRONT + self.near

    def ghosts(self) -> list[list[float]]:
        """The ghosts held now: [x ahead, y left (m), vx, vy (m/s), age (s), out of the
        zone for (s), lane half width (m)]."""
        return [g[:] for g in self._ghosts]

    def _trusted(self, row: np.ndarray) -> bool:
        box = row[7:11]
        return bool(box[3] > box[1]) and float(box[3]) < self.bottom_edge

    def _update_memory(self, o: np.ndarray, speed: float) -> list[list[float]]:
        """Match this step's rows to the memory; returns the remembered obstacles that were
        lost (not seen, or seen only through an untrusted box) this step."""
        a = min(1.0, self.dt / self.tau)
        predicted = [[m[0] + (m[2] - speed) * self.dt, m[1] + m[3] * self.dt, m[2], m[3],
                      m[4]] for m in self._memory]
        used: set[int] = set()
        new_memory, lost = [], []
        for row, lane in zip(o, self.lanes(o), strict=True):
            x, y, vx, vy = (float(v) for v in row[3:7])
            best, best_d = None, self.match_radius
            for j, m in enumerate(predicted):
                d = float(np.hypot(m[0] - x, m[1] - y))
                if j not in used and d < best_d:
                    best, best_d = j, d
            if not self._trusted(row):
                if best is not None:
                    used.add(best)
                    lost.append(predicted[best])
                continue
            if best is None:
                new_memory.append([x, y, vx + speed, vy, float(lane)])
                continue
            used.add(best)
            m = predicted[best]
            new_memory.append([x, y, (1 - a) * m[2] + a * (vx + speed),
                               (1 - a) * m[3] + a * vy, float(lane)])
        lost += [m for j, m in enumerate(predicted) if j not in used]
        self._memory = new_memory
        return lost

    def speed(self, obs) -> float:
        o = _present(obs)
        speed = float(obs["machine"][0])
        trusted = np.array([r[3:5] for r in o if self._trusted(r)]).reshape(-1, 2)
        for g in self._ghosts:  # ghosts move with their own velocity
            g[0] += (g[2] - speed) * self.dt
            g[1] += g[3] * self.dt
            g[4] += self.dt
            g[5] = 0.0 if self._in_zone(g[0], g[1], g[6]) else g[5] + self.dt
        for x, y, vx, vy, lane in self._update_memory(o, speed):
            if self._in_zone(x, y, lane):
                v = np.hypot(vx, vy)
                k = min(1.0, self.max_speed / v) if v > 0 else 1.0
                self._ghosts.append([x, y, vx * k, vy * k, 0.0, 0.0, lane])
        self._ghosts = [g for g in self._ghosts if g[5] < self.margin
                        and g[4] < self.max_hold
                        and not (len(trusted) and np.min(np.hypot(trusted[:, 0] - g[0],
                                                                  trusted[:, 1] - g[1]))
                                 < self.match_radius)]
        v = super().speed(obs)
        if self._ghosts:
            self._clear_for = 0.0
            return 0.0
        return v


POLICIES: dict[str, Callable] = {
    "always_go": AlwaysGo,
    "stop_if_in_path": StopIfInPath,
    "slow_down_by_ttc": SlowDownByTtc,
    "stop_until_clear": StopUntilClear,
}


def make(name: str, env, **params) -> Policy:
    """Baseline ``name`` for ``env`` (a PaddyAvoid env, wrapped or not)."""
    if name not in POLICIES:
        raise InputError(f"unknown policy {name!r}; the baselines are: {', '.join(POLICIES)}")
    base = getattr(env, "unwrapped", env)
    if name != "always_go" and base.obs_mode == "image":
        raise InputError(f"policy {name} reads obstacle features; it cannot run on "
                         "obs='image' (use ground_truth or tracks)")
    if base.config["obs_layout"] != "dict" or base.config["action"] == "continuous_normalized":
        raise InputError(f"policy {name} reads the dict observation and answers in m/s: run "
                         "it with obs_layout dict and action continuous or discrete")
    return POLICIES[name](env, **params)
