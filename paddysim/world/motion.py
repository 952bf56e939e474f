"""Motion scripts: how an actor's root moves and which posture it holds, step by step.

A script is a list of steps, run in order, in field coordinates (m, rad):

- ``("walk_to", (x, y), speed)`` — walk (or wade) to a point at ``speed`` m/s;
- ``("hold", posture, seconds)`` — stay in place in a posture (``pause`` = ``stand``);
- ``("delay", posture, seconds)`` — as ``hold``, but not a step of the script (the env's
  random wait before it, :mod:`paddysim.envs.randomize`);
- ``("turn_to", heading, seconds)`` — turn on the spot to a heading;
- ``("wander", radius, seconds, speed)`` — random waypoints within ``radius`` m of where
  the step began, drawn from the actor's seeded generator;
- ``("follow", actor_id, distance, seconds, speed)`` — walk behind another actor;
- ``("when", condition)`` — wait, holding the position and posture the step before left
  (the start, for a first step), until ``condition.holds(x, y, context)`` (a
  :class:`paddysim.world.triggers.Condition` on the read-only
  :class:`~paddysim.world.triggers.TriggerContext` the world passes each step); the next
  step then starts in the same world step. It is not a script step of its own.

After the last step the actor holds its last posture. The steps given at construction
are the script (``script_done`` counts those finished, for ``after:`` triggers); steps
inserted later (an env's reaction) are not counted.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from paddysim.world.triggers import TriggerContext

TURN_RATE = 2.0  # rad/s
ACCEL = 1.5  # m/s^2


def wrap(angle: float) -> float:
    """Angle wrapped to (-pi, pi]."""
    return float((angle + math.pi) % (2 * math.pi) - math.pi)


class ScriptStep(tuple):
    """A step of the actor's own script (a plain step tuple otherwise)."""

    __slots__ = ()


@dataclass
class Motion:
    """Root state (x, y m; heading rad; speed m/s) driven by a script."""

    x: float
    y: float
    heading: float
    steps: list[tuple]
    rng: np.random.Generator
    rest_posture: str = "stand"
    speed: float = 0.0
    posture: str = "stand"
    step_index: int = 0
    _elapsed: float = 0.0
    _wander_goal: np.ndarray | None = None
    _wander_centre: np.ndarray | None = None
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))
    distance_walked: float = 0.0
    script_done: int = 0

    def __post_init__(self) -> None:
        # a "delay" (an env's random wait before the script) holds like "hold" but is not a
        # step of the script: after: triggers count the script's own steps
        self.steps = [s if s[0] == "when" else ("hold", *s[1:]) if s[0] == "delay"
                      else ScriptStep(s) for s in self.steps]

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])

    @property
    def done(self) -> bool:
        return self.step_index >= len(self.steps)

    def _advance(self) -> None:
        if isinstance(self.steps[self.step_index], ScriptStep):
            self.script_done += 1
        self.step_index += 1
        self._elapsed = 0.0
        self._wander_goal = self._wander_centre = None

    def _walk_towards(self, goal, speed: float, dt: float,
                      stop_radius: float = 0.05) -> bool:
        """Move towards ``goal`` (x, y); True when it is reached. Plain float arithmetic:
        this runs for every walking actor at every world step."""
        dx, dy = float(goal[0]) - self.x, float(goal[1]) - self.y
        dist = math.hypot(dx, dy)
        if dist < stop_radius:
            self.speed = 0.0
            return True
        dh = wrap(math.atan2(dy, dx) - self.heading)
        turn = TURN_RATE * dt
        self.heading = wrap(self.heading + min(max(dh, -turn), turn))
        target = speed if abs(dh) < 1.2 else 0.2 * speed  # slow while turning sharply
        accel = ACCEL * dt
        self.speed += min(max(target - self.speed, -accel), accel)
        step = min(self.speed * dt, dist)
        self.x += step * math.cos(self.heading)
        self.y += step * math.sin(self.heading)
        self.distance_walked += step
        self.posture = "walk"
        return False

    def step(self, dt: float, positions: Callable[[int], np.ndarray | None],
             context: TriggerContext | None = None) -> None:
        """Advance ``dt`` seconds; ``positions(actor_id)`` gives other actors' (x, y);
        ``context`` is what ``when`` steps read (without one they keep waiting)."""
        x0, y0 = self.x, self.y
        self._run(dt, positions, context)
        self.velocity = np.array([(self.x - x0) / dt, (self.y - y0) / dt])

    def _run(self, dt: float, positions: Callable[[int], np.ndarray | None],
             context: TriggerContext | None) -> None:
        if self.done:
            self.speed = 0.0
            if self.posture == "walk":
                self.posture = self.rest_posture
            return
        kind, *args = self.steps[self.step_index]
        self._elapsed += dt
        if kind == "when":
            if context is not None and args[0].holds(self.x, self.y, context):
                self._advance()
                self._run(dt, positions, context)  # the triggered step starts now
                return
            self.speed = 0.0
            if self.posture == "walk":
                self.posture = self.rest_posture
        elif kind == "walk_to":
            if self._walk_towards(args[0], args[1], dt):
                self.posture = self.rest_posture
                self._advance()
        elif kind == "hold":
            self.speed, self.posture = 0.0, args[0]
            if self._elapsed >= args[1]:
                self._advance()
        elif kind == "turn_to":
            self.speed = 0.0
            self.posture = self.rest_posture
            dh = wrap(args[0] - self.heading)
            turn = TURN_RATE * dt
            self.heading = wrap(self.heading + min(max(dh, -turn), turn))
            if self._elapsed >= args[1] and abs(dh) < 1e-3:
                self._advance()
        elif kind == "wander":
            radius, seconds, speed = args
            if self._wander_centre is None:
                self._wander_centre = self.xy
            if self._wander_goal is None:
                ang, r = self.rng.uniform(0, 2 * np.pi), radius * np.sqrt(self.rng.random())
                self._wander_goal = self._wander_centre + r * np.array([np.cos(ang), np.sin(ang)])
            if self._walk_towards(self._wander_goal, speed, dt, stop_radius=0.15):
                self._wander_goal = None
            if self._elapsed >= seconds:
                self.posture = self.rest_posture
                self._advance()
        elif kind == "follow":
            target_id, distance, seconds, speed = args
            target = positions(target_id)
            if target is not None:
                d = target - self.xy
                gap = float(np.hypot(*d))
                if gap > distance:
                    goal = target - d / max(gap, 1e-6) * distance
                    self._walk_towards(goal, speed, dt, stop_radius=0.02)
                else:
                    self.speed, self.posture = 0.0, self.rest_posture
            if self._elapsed >= seconds:
                self._advance()
        else:  # validated by the scenario schema; never reached
            raise ValueError(f"unknown motion step {kind!r}")
