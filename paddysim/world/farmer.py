"""A procedural farmer: parts, postures and a walking gait, by forward kinematics.

The root frame sits on the water surface (z = 0) under the pelvis, x forward, y left;
the soles are ``sink`` metres below the water (wading in mud). Segment lengths scale with
the body height (anthropometric ratios). Postures are vectors of joint angles (radians);
:func:`pose_parts` turns one into part poses (P, 3) and (P, 3, 3) in the root frame.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from paddysim.world import meshes
from paddysim.world.body import Part
from paddysim.world.bullet import align_z_to, rot_y

# joint-angle vector layout (radians)
JOINTS = ("torso", "head", "hip_l", "hip_r", "knee_l", "knee_r", "sh_l", "sh_r",
          "el_l", "el_r")
_J = {name: i for i, name in enumerate(JOINTS)}

POSTURES: dict[str, np.ndarray] = {
    "stand": np.array([0.02, 0.0, 0.0, 0.0, 0.05, 0.05, 0.05, 0.05, 0.15, 0.15]),
    "walk": np.array([0.06, 0.0, 0.0, 0.0, 0.1, 0.1, 0.0, 0.0, 0.25, 0.25]),
    "squat": np.array([0.35, 0.2, 1.9, 1.9, 2.3, 2.3, 0.9, 0.9, 0.9, 0.9]),
    "bend": np.array([1.35, -0.5, 0.15, 0.15, 0.2, 0.2, 1.55, 1.35, 0.2, 0.35]),
}

SKIN_TONES = [(0.87, 0.69, 0.53), (0.76, 0.57, 0.42), (0.63, 0.45, 0.32), (0.49, 0.34, 0.23)]
CLOTHES = [(0.15, 0.25, 0.55), (0.7, 0.15, 0.12), (0.85, 0.85, 0.82), (0.2, 0.45, 0.25),
           (0.55, 0.5, 0.35), (0.35, 0.35, 0.38), (0.9, 0.6, 0.15), (0.45, 0.2, 0.45)]


@dataclass(frozen=True)
class FarmerLooks:
    """Sizes (m) and colours (RGB 0..1) of one farmer."""

    height: float
    shirt: tuple[float, float, float]
    trousers: tuple[float, float, float]
    skin: tuple[float, float, float]
    hat: bool
    sink: float = 0.22  # sole depth below the water surface (m)
    # what tells two farmers in one outfit apart: long sleeves cover the forearms, rolled
    # trousers bare the shins, and ``build`` scales girth (not height); the defaults are
    # the looks every farmer had before these keys existed
    sleeves: str = "short"
    rolled: bool = True
    build: float = 1.0


def with_overrides(looks: FarmerLooks, overrides: dict) -> FarmerLooks:
    """``looks`` with the scenario's ``looks`` keys that are set (colours as lists)."""
    keys = ("shirt", "trousers", "skin", "sleeves", "rolled", "build")
    given = {k: (tuple(overrides[k]) if isinstance(overrides[k], list) else overrides[k])
             for k in keys if overrides.get(k) is not None}
    return replace(looks, **given)


def random_looks(rng: np.random.Generator, height: float | None = None,
                 hat: bool | None = None) -> FarmerLooks:
    """Draw a farmer's looks from ``rng`` (heights 1.50–1.85 m)."""
    return FarmerLooks(
        height=float(height if height is not None else rng.uniform(1.50, 1.85)),
        shirt=CLOTHES[int(rng.integers(len(CLOTHES)))],
        trousers=CLOTHES[int(rng.integers(len(CLOTHES)))],
        skin=SKIN_TONES[int(rng.integers(len(SKIN_TONES)))],
        hat=bool(hat if hat is not None else rng.random() < 0.6),
    )


def _dims(h: float) -> dict[str, float]:
    return dict(thigh=0.245 * h, shin=0.285 * h, torso=0.29 * h, hip_w=0.055 * h,
                shoulder_w=0.115 * h, upper_arm=0.175 * h, forearm=0.165 * h,
                r_thigh=0.042 * h, r_shin=0.032 * h, r_arm=0.026 * h, r_fore=0.022 * h,
                head=0.065 * h, neck=0.035 * h)


def build_parts(looks: FarmerLooks) -> list[Part]:
    """The farmer's parts, in the order :func:`pose_parts` poses them."""
    d = _dims(looks.height)
    h, g = looks.height, looks.build  # g: girth, on radii and widths only
    rgba = lambda c: (*c, 1.0)  # noqa: E731
    shins = looks.skin if looks.rolled else looks.trousers
    forearms = looks.shirt if looks.sleeves == "long" else looks.skin
    parts = [
        Part("pelvis", "ellipsoid", (0.075 * h * g, 0.10 * h * g, 0.06 * h),
             rgba(looks.trousers)),
        Part("torso", "ellipsoid", (0.065 * h * g, 0.105 * h * g, 0.165 * h), rgba(looks.shirt)),
        Part("head", "ellipsoid", (0.058 * h, 0.052 * h, d["head"]), rgba(looks.skin)),
        Part("thigh_l", "capsule", (d["r_thigh"] * g, d["thigh"]), rgba(looks.trousers)),
        Part("thigh_r", "capsule", (d["r_thigh"] * g, d["thigh"]), rgba(looks.trousers)),
        Part("shin_l", "capsule", (d["r_shin"] * g, d["shin"] - d["r_shin"]), rgba(shins)),
        Part("shin_r", "capsule", (d["r_shin"] * g, d["shin"] - d["r_shin"]), rgba(shins)),
        Part("arm_l", "capsule", (d["r_arm"] * g, d["upper_arm"]), rgba(looks.shirt)),
        Part("arm_r", "capsule", (d["r_arm"] * g, d["upper_arm"]), rgba(looks.shirt)),
        Part("fore_l", "capsule", (d["r_fore"] * g, d["forearm"]), rgba(forearms)),
        Part("fore_r", "capsule", (d["r_fore"] * g, d["forearm"]), rgba(forearms)),
    ]
    if looks.hat:
        parts.append(Part("hat", "mesh", (), (0.86, 0.78, 0.55, 1.0),
                          mesh=meshes.cone(0.21, 0.13), collide=False))
    return parts


def gait_angles(phase: float, amplitude: float = 0.38) -> np.ndarray:
    """Joint angles (len(JOINTS),) of a wading gait at ``phase`` (rad)."""
    q = POSTURES["walk"].copy()
    s, c = np.sin(phase), np.cos(phase)
    q[_J["hip_l"]], q[_J["hip_r"]] = amplitude * s, -amplitude * s
    # the swinging leg (hip moving forward) lifts its foot out of the mud
    q[_J["knee_l"]] = 0.1 + 0.75 * max(0.0, c)
    q[_J["knee_r"]] = 0.1 + 0.75 * max(0.0, -c)
    q[_J["sh_l"]], q[_J["sh_r"]] = -0.5 * amplitude * s, 0.5 * amplitude * s
    return q


def _segment(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return (a + b) / 2.0, align_z_to(b - a)


def pose_parts(looks: FarmerLooks, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Part poses for joint angles ``q``: positions (P, 3) m and rotations (P, 3, 3),
    in the root frame, in :func:`build_parts` order."""
    d = _dims(looks.height)
    d["hip_w"] *= looks.build
    d["shoulder_w"] *= looks.build
    sole = -looks.sink
    down = lambda ang: np.array([np.sin(ang), 0.0, -np.cos(ang)])  # noqa: E731
    legs = []
    for side in ("l", "r"):
        hip, knee = q[_J[f"hip_{side}"]], q[_J[f"knee_{side}"]]
        legs.append((hip, knee, d["thigh"] * np.cos(hip) + d["shin"] * np.cos(hip - knee)))
    hip_z = sole + max(leg[2] for leg in legs)
    pelvis = np.array([0.0, 0.0, hip_z])
    torso_r = rot_y(q[_J["torso"]])
    up = torso_r @ np.array([0.0, 0.0, 1.0])
    poses: list[tuple[np.ndarray, np.ndarray]] = [(pelvis + up * 0.02 * looks.height, torso_r)]
    chest = pelvis + up * d["torso"]
    poses.append((pelvis + up * d["torso"] * 0.55, torso_r))
    head_r = torso_r @ rot_y(q[_J["head"]])
    head_c = chest + up * d["neck"] + head_r @ np.array([0.0, 0.0, d["head"]])
    poses.append((head_c, head_r))
    knees, ankles = [], []
    for (hip, knee, _), y in zip(legs, (d["hip_w"], -d["hip_w"]), strict=True):
        hj = pelvis + np.array([0.0, y, 0.0])
        kj = hj + d["thigh"] * down(hip)
        knees.append((hj, kj))
        ankles.append((kj, kj + (d["shin"] - d["r_shin"]) * down(hip - knee)))
    poses += [_segment(*k) for k in knees] + [_segment(*a) for a in ankles]
    uppers, fores = [], []
    for side, y in (("l", d["shoulder_w"]), ("r", -d["shoulder_w"])):
        sh, el = q[_J[f"sh_{side}"]], q[_J[f"el_{side}"]]
        sj = chest - up * 0.03 * looks.height + np.array([0.0, y, 0.0])
        ej = sj + d["upper_arm"] * (torso_r @ down(sh))
        uppers.append((sj, ej))
        fores.append((ej, ej + d["forearm"] * (torso_r @ down(sh + el))))
    poses += [_segment(*u) for u in uppers] + [_segment(*f) for f in fores]
    if looks.hat:
        poses.append((head_c + head_r @ np.array([0.0, 0.0, d["head"] * 0.85]), head_r))
    pos = np.array([ps for ps, _ in poses])
    rot = np.array([r for _, r in poses])
    return pos, rot
