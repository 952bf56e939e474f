"""A procedural water buffalo: barrel body, four legs with a walking gait, neck, head,
curved horns, tail; postures ``stand``, ``walk`` and ``graze`` (head down to the water).

Root frame on the water surface under the body centre, x forward; soles ``sink`` m deep.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from paddysim.world.body import Part
from paddysim.world.bullet import align_z_to, rot_y

# posture vector: neck pitch (rad, + = head down), leg swing amplitude scale, head nod
POSTURES: dict[str, np.ndarray] = {
    "stand": np.array([-0.35, 0.0, 0.0]),
    "walk": np.array([-0.25, 1.0, 0.0]),
    "graze": np.array([0.95, 0.0, 0.25]),
}
HIDE_COLOURS = [(0.12, 0.12, 0.13), (0.2, 0.2, 0.21), (0.28, 0.27, 0.27), (0.33, 0.3, 0.3)]
HORN_SEGMENTS = 4


@dataclass(frozen=True)
class BuffaloLooks:
    """Size (shoulder height, m) and hide colour (RGB 0..1) of one buffalo."""

    shoulder: float
    hide: tuple[float, float, float]
    sink: float = 0.25
    # what tells two buffaloes of one coat apart: pale lower legs ("socks", common on
    # swamp buffaloes) and horn length (scale); the defaults are the looks every buffalo
    # had before these keys existed
    socks: bool = False
    horns: float = 1.0


SOCKS_RGB = (0.62, 0.58, 0.55)


def with_overrides(looks: BuffaloLooks, overrides: dict) -> BuffaloLooks:
    """``looks`` with the scenario's ``looks`` keys that are set (colours as lists)."""
    given = {k: (tuple(overrides[k]) if isinstance(overrides[k], list) else overrides[k])
             for k in ("hide", "socks", "horns") if overrides.get(k) is not None}
    return replace(looks, **given)


def random_looks(rng: np.random.Generator, shoulder: float | None = None) -> BuffaloLooks:
    """Draw a buffalo's looks (shoulder 1.3–1.5 m, dark grey to black)."""
    return BuffaloLooks(
        shoulder=float(shoulder if shoulder is not None else rng.uniform(1.3, 1.5)),
        hide=HIDE_COLOURS[int(rng.integers(len(HIDE_COLOURS)))],
    )


def _k(looks: BuffaloLooks) -> float:
    return looks.shoulder / 1.4


def build_parts(looks: BuffaloLooks) -> list[Part]:
    """Parts in :func:`pose_parts` order: body, neck, head, 4 x (upper, lower leg), tail,
    2 x HORN_SEGMENTS horn pieces."""
    k = _k(looks)
    hide = (*looks.hide, 1.0)
    darker = (*(c * 0.8 for c in looks.hide), 1.0)
    parts = [
        Part("body", "ellipsoid", (0.95 * k, 0.38 * k, 0.36 * k), hide),
        Part("neck", "capsule", (0.17 * k, 0.42 * k), hide),
        Part("head", "ellipsoid", (0.28 * k, 0.14 * k, 0.15 * k), darker),
    ]
    for leg in ("fl", "fr", "hl", "hr"):
        parts.append(Part(f"upper_{leg}", "capsule", (0.09 * k, 0.38 * k), hide))
        lower = (*SOCKS_RGB, 1.0) if looks.socks else darker
        parts.append(Part(f"lower_{leg}", "capsule", (0.055 * k, 0.42 * k), lower))
    parts.append(Part("tail", "capsule", (0.025 * k, 0.55 * k), darker, collide=False))
    horn = (0.62, 0.58, 0.5, 1.0)
    for side in ("l", "r"):
        for i in range(HORN_SEGMENTS):
            r = (0.045 - 0.008 * i) * k
            parts.append(Part(f"horn_{side}{i}", "capsule", (r, 0.13 * k * looks.horns), horn,
                              collide=False))
    return parts


def pose_parts(looks: BuffaloLooks, q: np.ndarray, phase: float) -> tuple[np.ndarray, np.ndarray]:
    """Part poses (P, 3), (P, 3, 3) in the root frame for posture ``q`` and gait ``phase``."""
    k = _k(looks)
    sole = -looks.sink
    body_c = np.array([0.0, 0.0, sole + looks.shoulder - 0.36 * k])
    poses: list[tuple[np.ndarray, np.ndarray]] = [(body_c, np.eye(3))]
    neck_pitch = q[0] + q[2] * np.sin(2 * phase)
    neck_base = body_c + np.array([0.78 * k, 0.0, 0.12 * k])
    neck_dir = np.array([np.cos(neck_pitch), 0.0, -np.sin(neck_pitch)]) + np.array([0.0, 0, 0.3])
    neck_dir /= np.linalg.norm(neck_dir)
    neck_end = neck_base + neck_dir * 0.45 * k
    poses.append(((neck_base + neck_end) / 2, align_z_to(neck_end - neck_base)))
    head_pitch = neck_pitch + 0.5
    head_axis = np.array([np.cos(head_pitch), 0.0, -np.sin(head_pitch)])
    head_c = neck_end + head_axis * 0.2 * k
    head_r = rot_y(head_pitch)
    poses.append((head_c, head_r))
    swing = 0.35 * q[1]
    offsets = {"fl": 0.0, "fr": np.pi, "hl": np.pi, "hr": 0.0}  # diagonal pairs together
    for leg, (lx, ly) in zip(offsets, [(0.62, 0.2), (0.62, -0.2), (-0.62, 0.2), (-0.62, -0.2)],
                             strict=True):
        a = swing * np.sin(phase + offsets[leg])
        knee_bend = 0.5 * q[1] * max(0.0, np.cos(phase + offsets[leg]))
        hip = body_c + np.array([lx * k, ly * k, -0.12 * k])
        upper_len = (hip[2] - sole) * 0.48
        knee = hip + upper_len * np.array([np.sin(a), 0.0, -np.cos(a)])
        lower_dir = np.array([np.sin(a - knee_bend), 0.0, -np.cos(a - knee_bend)])
        foot = knee + lower_dir * (knee[2] - sole) / max(np.cos(a - knee_bend), 0.5)
        poses.append(((hip + knee) / 2, align_z_to(knee - hip)))
        poses.append(((knee + foot) / 2, align_z_to(foot - knee)))
    tail_top = body_c + np.array([-0.93 * k, 0.0, 0.2 * k])
    tail_end = tail_top + np.array([-0.12 * k, 0.04 * np.sin(phase) * k, -0.55 * k])
    poses.append(((tail_top + tail_end) / 2, align_z_to(tail_end - tail_top)))
    # horns sweep out sideways, back and up in an arc, from the top of the head
    for side in (1.0, -1.0):
        prev = head_c + head_r @ np.array([-0.12 * k, side * 0.07 * k, 0.12 * k])
        for i in range(HORN_SEGMENTS):
            ang = (i + 1) / HORN_SEGMENTS * 1.9
            step = 0.14 * k * looks.horns * np.array([-0.35 - 0.4 * np.sin(ang) + 0.2, side * np.cos(ang * 0.7),
                                        0.45 * np.sin(ang)])
            nxt = prev + step
            poses.append(((prev + nxt) / 2, align_z_to(nxt - prev)))
            prev = nxt
    return np.array([ps for ps, _ in poses]), np.array([r for _, r in poses])
