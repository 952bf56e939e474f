"""The test objects of the detection-area map: each class in a posture, still or moving.

A target names the actor kind, its posture and, for a moving one, its walking speed
(m/s, across the lane: heading ±90° from the machine's, give or take ``HEADING_SPREAD``).
``back``, ``front``, ``side`` and ``height`` bound the body in its own frame (m behind and
ahead of the root along its heading, to either side, and above the water; the parts'
sizes included, for every look and gait phase), to plan which targets share a frame
without their boxes meeting.
"""

from __future__ import annotations

from dataclasses import dataclass

from perception.errors import InputError


@dataclass(frozen=True)
class Target:
    name: str
    kind: str  # farmer | buffalo
    posture: str  # the actor posture held (walk: the gait)
    speed: float = 0.0  # m/s; 0 = still
    back: float = 0.2  # m behind the root
    front: float = 0.25  # m ahead of the root
    side: float = 0.35  # m to either side
    height: float = 1.95  # m above the water

    @property
    def moving(self) -> bool:
        return self.speed > 0

    @property
    def class_name(self) -> str:
        return "person" if self.kind == "farmer" else "water_buffalo"


TARGETS: dict[str, Target] = {t.name: t for t in (
    Target("farmer_standing", "farmer", "stand"),
    Target("farmer_walking", "farmer", "walk", speed=0.9, back=0.45, front=0.4),
    Target("farmer_squatting", "farmer", "squat", back=0.2, front=0.7, height=1.2),
    Target("farmer_bending", "farmer", "bend", back=0.2, front=0.95, height=1.4),
    Target("buffalo_standing", "buffalo", "stand", back=1.35, front=1.85, side=0.8),
    Target("buffalo_walking", "buffalo", "walk", speed=0.7, back=1.35, front=1.85, side=0.8),
    Target("buffalo_grazing", "buffalo", "graze", back=1.35, front=1.85, side=0.8,
           height=1.35),
)}
DEFAULT_TARGETS = ("farmer_standing", "farmer_walking", "farmer_squatting", "farmer_bending",
                   "buffalo_standing", "buffalo_walking")
PLACEMENTS = ("free", "row", "between")  # across the seedling rows (plan.snap_lateral)
HEADING_SPREAD = 0.35  # rad: a walker's heading off the perpendicular crossing, at most


def parse_targets(text: str) -> tuple[Target, ...]:
    """``--targets a,b,…`` → targets, in the order given; an unknown or repeated name is an
    InputError listing the known ones."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise InputError("--targets: give one or more of " + ", ".join(TARGETS) + ".")
    for n in names:
        if n not in TARGETS:
            raise InputError(f"--targets {n!r}: not a target; known: {', '.join(TARGETS)}.")
    if len(set(names)) != len(names):
        raise InputError(f"--targets {text!r}: a target is named twice.")
    return tuple(TARGETS[n] for n in names)
