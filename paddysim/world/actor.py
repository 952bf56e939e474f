"""Actors: farmers and water buffaloes — looks, parts, a motion script, and posing.

``Actor.step`` advances the motion and the posture (blended over ~0.4 s) in numpy only;
``Actor.sync`` pushes the pose to PyBullet, which the world does only before a render or
a collision query, so that stepping without a camera stays cheap.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from paddysim.world import buffalo, farmer
from paddysim.world.body import KinematicBody
from paddysim.world.bullet import rot_z
from paddysim.world.frustum import Frustum
from paddysim.world.motion import Motion
from paddysim.world.triggers import TriggerContext

CLASS_OF_KIND = {"farmer": "person", "buffalo": "water_buffalo"}
BLEND_TIME = 0.4  # s to blend into a new posture


@dataclass
class Actor:
    """One moving obstacle with a stable id (from 1) and a class name."""

    actor_id: int
    kind: str
    looks: farmer.FarmerLooks | buffalo.BuffaloLooks
    motion: Motion
    body: KinematicBody
    q: np.ndarray  # current joint/posture vector
    phase: float = 0.0

    @property
    def class_name(self) -> str:
        return CLASS_OF_KIND[self.kind]

    @property
    def radius(self) -> float:
        """A bounding radius (m) around the root, for cheap proximity tests."""
        return 0.45 if self.kind == "farmer" else 1.3

    @property
    def height(self) -> float:
        if isinstance(self.looks, farmer.FarmerLooks):
            return self.looks.height
        return self.looks.shoulder

    def step(self, dt: float, positions: Callable[[int], np.ndarray | None],
             context: TriggerContext | None = None) -> None:
        """Advance ``dt`` s: the motion (``context`` for its ``when`` steps), then the
        posture."""
        self.motion.step(dt, positions, context)
        if self.kind == "farmer":
            stride = 0.34 * self.looks.height  # short strides when wading
            self.phase = self.motion.distance_walked / stride * np.pi
            target = farmer.gait_angles(self.phase) if self.motion.posture == "walk" \
                else farmer.POSTURES[self.motion.posture]
        else:
            self.phase = self.motion.distance_walked / (0.9 * self.looks.shoulder) * np.pi
            target = buffalo.POSTURES[self.motion.posture]
        alpha = min(1.0, dt / BLEND_TIME) if self.motion.posture != "walk" else \
            min(1.0, dt / 0.1)
        self.q = self.q + (target - self.q) * alpha

    def part_poses(self) -> tuple[np.ndarray, np.ndarray]:
        if self.kind == "farmer":
            return farmer.pose_parts(self.looks, self.q)
        return buffalo.pose_parts(self.looks, self.q, self.phase)

    def sync(self, frustum: Frustum | None = None, solid_only: bool = False) -> None:
        """Push the current pose to the PyBullet bodies (and their mirrors); parts outside
        ``frustum``, when given, are parked; ``solid_only`` places only the parts that
        collide (see ``KinematicBody.set_pose``)."""
        pos, rot = self.part_poses()
        root = np.array([self.motion.x, self.motion.y, 0.0])
        self.body.set_pose(root, rot_z(self.motion.heading), pos, rot, frustum, solid_only)


def make_actor(client: int, actor_id: int, kind: str, motion: Motion, rng: np.random.Generator,
               reflect: bool, looks_overrides: dict) -> Actor:
    """Build an actor's looks (drawn from ``rng`` unless overridden) and bodies."""
    if kind == "farmer":
        looks = farmer.random_looks(rng, looks_overrides.get("height"), looks_overrides.get("hat"))
        looks = farmer.with_overrides(looks, looks_overrides.get("looks") or {})
        parts = farmer.build_parts(looks)
        q = farmer.POSTURES[motion.posture if motion.posture != "walk" else "stand"].copy()
    else:
        looks = buffalo.random_looks(rng, looks_overrides.get("shoulder"))
        looks = buffalo.with_overrides(looks, looks_overrides.get("looks") or {})
        parts = buffalo.build_parts(looks)
        motion.rest_posture = "stand"
        q = buffalo.POSTURES["stand"].copy()
    body = KinematicBody(client, parts, reflect=reflect)
    return Actor(actor_id, kind, looks, motion, body, q)
