"""Perception latency for PaddyAvoid: the policy sees the obstacles late.

The env computes each step's obstacle rows from the frame rendered at that step and hands
them over at once, so a stack that runs at 5 FPS on the machine's computer earns the same
safety as a fast one. :class:`PerceptionLatency` wraps the env and delivers the perception
part of the observation (``obstacles``, and ``memory`` when present, which is built from
it) as it would arrive from a stack that

- takes a frame every ``1 / rate_hz`` s (``rate_hz`` None: every env step), the latest env
  step at or before each refresh instant, and
- hands its result over ``latency_s`` after that frame was taken.

At env step ``k`` (time ``k * dt``) the policy gets the newest result whose frame step
``j`` satisfies ``j * dt + latency_s <= k * dt``; before the first one arrives, no
obstacle at all. The ``machine`` features (speed, cross-track error, progress) are the
machine's own state and stay current. The rows keep the machine frame of the frame they
came from: a late track is where the person *was*, relative to where the machine *was*,
which is what a real late track is.

With ``rate_hz`` None the delay is ``ceil(latency_s / dt)`` steps: a latency is rounded up
to whole env steps. ``info["latency"]`` reports per step: ``source_step`` (the frame step
the delivered obstacles came from, None before the first), ``age_s`` and
``perception_ms`` (the wall time this step's frame spent in detect + encode + track, None
without a perception stack) and ``fresh_obstacles`` (the undelayed rows, for scoring what
the stack saw as against what the policy was told).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from perception.errors import InputError

DELAYED_KEYS = ("obstacles", "memory")  # the parts of the observation perception makes
_EPS = 1e-9


def frame_steps(dt: float, rate_hz: float | None, steps: int) -> list[int]:
    """The env steps (0..steps-1) whose frames a stack running at ``rate_hz`` takes: the
    latest step at or before each refresh instant ``m / rate_hz`` s (every step when
    ``rate_hz`` is None or at least the env's rate)."""
    if rate_hz is None or rate_hz * dt >= 1.0 - _EPS:
        return list(range(steps))
    out: list[int] = []
    m = 0
    while True:
        j = math.floor(m / rate_hz / dt + _EPS)
        if j >= steps:
            return out
        if not out or j != out[-1]:
            out.append(j)
        m += 1


def delivered_step(k: int, dt: float, latency_s: float, rate_hz: float | None) -> int | None:
    """The frame step whose result the policy holds at env step ``k`` (None before the
    first result arrives). Module docstring for the rule."""
    newest = None
    for j in frame_steps(dt, rate_hz, k + 1):
        if j * dt + latency_s <= k * dt + _EPS:
            newest = j
    return newest


def check_latency(latency_s: float, rate_hz: float | None, where: str = "latency") -> None:
    """InputError unless the latency is finite and >= 0 (s) and the rate finite and > 0."""
    if not (isinstance(latency_s, (int, float)) and math.isfinite(latency_s)
            and latency_s >= 0):
        raise InputError(f"{where}: the latency must be a finite number of seconds >= 0, "
                         f"got {latency_s!r}")
    if rate_hz is not None and not (math.isfinite(rate_hz) and rate_hz > 0):
        raise InputError(f"{where}: the rate must be a finite number of Hz > 0, got "
                         f"{rate_hz!r}")


class PerceptionLatency(gym.Wrapper):
    """Deliver a PaddyAvoid env's obstacle observation late (module docstring).

    ``latency_s``: age of each result when it arrives (s, >= 0); ``rate_hz``: how often
    the stack takes a frame (Hz; None = every env step). With ``latency_s`` 0 and no rate
    the observations pass through unchanged."""

    def __init__(self, env: gym.Env, latency_s: float = 0.0, rate_hz: float | None = None
                 ) -> None:
        super().__init__(env)
        check_latency(latency_s, rate_hz)
        self.latency_s = float(latency_s)
        self.rate_hz = None if rate_hz is None else float(rate_hz)
        self.dt = float(env.unwrapped.dt)
        self._history: list[dict] = []  # the perception part of each step's observation
        self._frames: list[int] = []
        self._k = 0
        self._timings_seen = 0

    @property
    def delay_steps(self) -> int:
        """Env steps between a frame and its result without a rate (the latency rounded up
        to whole steps)."""
        return math.ceil(self.latency_s / self.dt - _EPS) if self.latency_s > 0 else 0

    def _perception_ms(self) -> float | None:
        """Wall ms the newest frame spent in detect + encode + track (None without a
        stack, or when this step ran none)."""
        pipeline = getattr(self.env.unwrapped, "perception", None)
        timings = getattr(getattr(pipeline, "stack", None), "timings", None)
        if not timings:
            return None
        n = len(timings.get("track") or timings.get("detect") or [])
        if n <= self._timings_seen:
            return None
        self._timings_seen = n
        return 1000.0 * sum(v[-1] for v in timings.values() if len(v) >= n)

    def _deliver(self, obs: dict) -> tuple[dict, dict]:
        k = self._k
        self._history.append({key: obs[key] for key in DELAYED_KEYS if key in obs})
        j = self._source(k)
        out = dict(obs)
        for key in DELAYED_KEYS:
            if key in obs:
                out[key] = self._history[j][key] if j is not None else np.zeros_like(obs[key])
        meta = {"source_step": j, "age_s": None if j is None else round((k - j) * self.dt, 6),
                "latency_s": self.latency_s, "rate_hz": self.rate_hz,
                "perception_ms": self._perception_ms(),
                "fresh_obstacles": obs.get("obstacles")}
        return out, meta

    def _source(self, k: int) -> int | None:
        if self.rate_hz is None:  # the common case in O(1)
            j = k - self.delay_steps
            return j if j >= 0 else None
        while self._frames and self._frames[-1] > k:
            self._frames.pop()
        for j in frame_steps(self.dt, self.rate_hz, k + 1)[len(self._frames):]:
            self._frames.append(j)
        newest = None
        for j in reversed(self._frames):
            if j * self.dt + self.latency_s <= k * self.dt + _EPS:
                newest = j
                break
        return newest

    def reset(self, **kwargs) -> tuple[Any, dict]:
        obs, info = self.env.reset(**kwargs)
        self._history, self._frames, self._k, self._timings_seen = [], [], 0, 0
        obs, info["latency"] = self._deliver(obs)
        return obs, info

    def step(self, action):
        obs, r, terminated, truncated, info = self.env.step(action)
        self._k += 1
        obs, info["latency"] = self._deliver(obs)
        return obs, r, terminated, truncated, info
