"""Actors that yield to the machine (a scenario actor's ``yield: true``).

By default an actor follows its script and walks through the machine's body when the two
meet. A yielding actor keeps out of a *keep-out box* around the machine: its footprint
(see :mod:`paddysim.envs.geometry`) grown by the actor's bounding radius and a margin.
Each world step, after the actor's own motion, the step is corrected in the machine frame:

- a step that would end inside the box slides along the face it meets (its inward part
  removed), so a farmer walking past the machine's side walks along it;
- when sliding leaves less than half the intended step (walking straight at a face), the
  actor steps sideways along that face instead, away from the machine's centre line (or
  along it, for the side faces), at the speed it was walking: it steps around the machine;
- a walking actor the machine has driven into (already inside the box) steps out along
  the nearest face; a standing one does not move, and the machine may still drive into it
  (that stays the machine's collision: yielding is about the actor's own motion).

The result: a yielding actor's own motion never takes it into the keep-out box, so it never
walks into a standing machine. Pure float arithmetic: it runs every world step.
"""

from __future__ import annotations

import math

from paddysim.envs.geometry import FRONT, HALF_WIDTH, REAR

# m beyond the actor's bounding radius: wider than the env's collision safety radius
# (0.2 m), with room for bodies that reach past their bounding radius, so an actor that
# stops at the box's edge beside a machine driving past is a near miss, not a collision
MARGIN = 0.4


def keep_out(radius: float, margin: float = MARGIN) -> tuple[float, float, float]:
    """(rear, front, half width) of the keep-out box in the machine frame (m)."""
    grow = radius + margin
    return REAR - grow, FRONT + grow, HALF_WIDTH + grow


def inside(ax: float, ay: float, box: tuple[float, float, float]) -> bool:
    rear, front, half = box
    return rear < ax < front and abs(ay) < half


def _faces(ax: float, ay: float, box: tuple[float, float, float]) -> list[str]:
    """The faces of ``box`` (rear, front, left, right), nearest the machine-frame point
    (ax, ay) first."""
    rear, front, half = box
    gaps = {"front": abs(ax - front), "rear": abs(ax - rear), "left": abs(ay - half),
            "right": abs(ay + half)}
    return sorted(gaps, key=gaps.get)


def _candidates(face: str, ay0: float, dx: float, dy: float, length: float):
    """The slide along ``face`` (when it keeps half the step or more), then the step along
    the face at full length (away from the centre line for the front and rear faces)."""
    if face in ("front", "rear"):
        slide, tangent = (0.0, dy), (0.0, length if ay0 >= 0 else -length)
    else:
        slide, tangent = (dx, 0.0), (length if dx >= 0 else -length, 0.0)
    if math.hypot(*slide) >= 0.5 * length:
        yield slide
    yield tangent


def corrected_step(ax0: float, ay0: float, dx: float, dy: float,
                   box: tuple[float, float, float]) -> tuple[float, float]:
    """The step (dx, dy) (m, machine frame) a yielding actor at (ax0, ay0) takes instead of
    the intended (dx, dy); unchanged when it ends outside ``box``. At a corner the two
    nearest faces are tried in turn; with no way out the actor waits a step (0, 0)."""
    if not inside(ax0 + dx, ay0 + dy, box):
        return dx, dy
    length = math.hypot(dx, dy)
    if inside(ax0, ay0, box):  # the machine came to it: step out along the nearest face
        return list(_candidates(_faces(ax0, ay0, box)[0], ay0, dx, dy, length))[-1]
    for face in _faces(ax0, ay0, box)[:2]:
        for sx, sy in _candidates(face, ay0, dx, dy, length):
            if not inside(ax0 + sx, ay0 + sy, box):
                return sx, sy
    return 0.0, 0.0


def apply(actor, before_xy, machine_xy, machine_yaw: float, dt: float) -> None:
    """Correct ``actor``'s last step (from field point ``before_xy``) so that it keeps out
    of the machine's keep-out box; updates its position, velocity and walked distance."""
    m = actor.motion
    dx_f, dy_f = m.x - before_xy[0], m.y - before_xy[1]
    if dx_f == 0.0 and dy_f == 0.0:
        return
    c, s = math.cos(machine_yaw), math.sin(machine_yaw)
    rx, ry = before_xy[0] - machine_xy[0], before_xy[1] - machine_xy[1]
    ax0, ay0 = c * rx + s * ry, -s * rx + c * ry
    dx, dy = c * dx_f + s * dy_f, -s * dx_f + c * dy_f
    box = keep_out(actor.radius)
    nx, ny = corrected_step(ax0, ay0, dx, dy, box)
    if (nx, ny) == (dx, dy):
        return
    fx, fy = c * nx - s * ny, s * nx + c * ny
    m.x, m.y = before_xy[0] + fx, before_xy[1] + fy
    m.distance_walked += math.hypot(nx, ny) - math.hypot(dx, dy)
    m.velocity[0], m.velocity[1] = fx / dt, fy / dt
