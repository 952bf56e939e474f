"""Triggers: a script step that starts ``when:`` a condition holds (scenario step key ``when``).

A ``when`` mapping names one or more quantities; all must hold. Each number is compared
with ``lt``, ``le``, ``gt``, ``ge`` (several in one mapping all must hold):

- ``distance_to_machine`` (m): from the actor's root (its centre on the water) to the
  machine's footprint, the box from the back of the planting float to the camera crossbar
  (:mod:`paddysim.envs.geometry`: ``REAR`` .. ``FRONT`` × ± ``HALF_WIDTH`` around the rear
  axle, the box :mod:`paddysim.world.yielding` grows into its keep-out box); 0 inside it.
  Straight ahead in the lane it is the distance ahead of the machine's front.
- ``time_to_collision`` (s): that distance over the rate at which the machine's current
  velocity closes it, the actor taken as standing (it is, while it waits); infinite when
  the machine is not closing; 0 inside the footprint.
- ``machine_passes``: ``along: S`` — the machine's rear axle (the point its path follower
  tracks) has gone ``S`` m along its path from its starting pose; ``point: [ahead, left]``
  — it has reached that scenario point's projection on the path.
- ``after: {actor: ID, step: K}`` — actor ``ID`` has finished its script step ``K``,
  counted from 1 (the first step is 1; steps an env inserts later do not count).
- ``time`` (s): since the scenario start.

A :class:`TriggerContext` is built once per world step, after the machine has moved and
before the actors move; actors step in file order and read each other's progress live,
so an actor later in the file sees an earlier one's progress of the same step. Pure
float arithmetic: no randomness, so the same seed gives the same bytes.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable
from dataclasses import dataclass

from paddysim.envs.geometry import FRONT, HALF_WIDTH, REAR

#: the comparisons of a ``when`` quantity, in the order they are checked
OPS: dict[str, Callable[[float, float], bool]] = {
    "lt": operator.lt, "le": operator.le, "gt": operator.gt, "ge": operator.ge}
#: the compared quantities, in the order they are checked
COMPARED = ("distance_to_machine", "time_to_collision", "time")


@dataclass(frozen=True)
class TriggerContext:
    """What a waiting step may read, read-only: the time at the end of this world step
    ``t`` (s), the machine's pose (``x``, ``y`` m, rear axle; ``yaw`` rad) and velocity
    (``vx``, ``vy`` m/s, field frame) after its move, its arc length ``along`` (m, along
    its path from its start), and ``finished(actor_id)``: how many script steps that actor
    has finished (0 for an unknown id)."""

    t: float
    x: float
    y: float
    yaw: float
    vx: float
    vy: float
    along: float
    finished: Callable[[int], int]

    def _nearest(self, px: float, py: float) -> tuple[float, float, float, float]:
        """(ax, ay, ex, ey): the field point (px, py) in the machine frame and its offset
        from the footprint's nearest point (0, 0 inside), m."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        rx, ry = px - self.x, py - self.y
        ax, ay = c * rx + s * ry, -s * rx + c * ry
        ex = ax - min(max(ax, REAR), FRONT)
        ey = ay - min(max(ay, -HALF_WIDTH), HALF_WIDTH)
        return ax, ay, ex, ey

    def distance_to_machine(self, px: float, py: float) -> float:
        """Distance (m) from the field point (px, py) to the machine's footprint."""
        _, _, ex, ey = self._nearest(px, py)
        return math.hypot(ex, ey)

    def time_to_collision(self, px: float, py: float) -> float:
        """Seconds until the machine's footprint reaches the standing point (px, py) at its
        current velocity (first order: distance over its rate of change); inf when the
        distance is not shrinking."""
        _, _, ex, ey = self._nearest(px, py)
        d = math.hypot(ex, ey)
        if d == 0.0:
            return 0.0
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        vx, vy = c * self.vx + s * self.vy, -s * self.vx + c * self.vy  # machine frame
        closing = (ex * vx + ey * vy) / d  # the point moves at -v relative to the machine
        return d / closing if closing > 1e-9 else math.inf


@dataclass(frozen=True)
class Condition:
    """A compiled ``when``: ``checks`` are (quantity, argument, comparison, bound) tuples
    checked in order; quantity is one of :data:`COMPARED`, ``along`` (argument unused) or
    ``finished`` (argument: the actor id)."""

    checks: tuple[tuple[str, int, str, float], ...]

    def holds(self, px: float, py: float, context: TriggerContext) -> bool:
        """True when every check holds for an actor standing at field point (px, py) m."""
        for quantity, arg, op, bound in self.checks:
            if quantity == "distance_to_machine":
                value = context.distance_to_machine(px, py)
            elif quantity == "time_to_collision":
                value = context.time_to_collision(px, py)
            elif quantity == "time":
                value = context.t
            elif quantity == "along":
                value = context.along
            else:  # "finished"
                value = float(context.finished(arg))
            if not OPS[op](value, bound):
                return False
        return True


def condition(when: dict, along_of_point: Callable[[list[float]], float]) -> Condition:
    """Compile a validated ``when`` mapping (see :data:`paddysim.scenario.schema.WHEN`);
    ``along_of_point([ahead, left])`` gives a scenario point's arc length (m) along the
    machine's path, counted from its start."""
    checks: list[tuple[str, int, str, float]] = []
    for quantity in COMPARED:
        bounds = when.get(quantity)
        for op in OPS:
            if bounds is not None and bounds.get(op) is not None:
                checks.append((quantity, 0, op, float(bounds[op])))
    passes = when.get("machine_passes")
    if passes is not None:
        along = passes["along"] if passes.get("along") is not None else \
            along_of_point(passes["point"])
        checks.append(("along", 0, "ge", float(along)))
    after = when.get("after")
    if after is not None:
        checks.append(("finished", int(after["actor"]), "ge", float(after["step"])))
    return Condition(tuple(checks))
