"""Domain randomisation: the ranges, and one episode's randomised scenario and looks.

An episode's draws come from ``stream(seed, f"episode-{index}")`` only, so an episode is
the same whichever process renders it and whatever else was generated before it.
Units: metres, seconds, degrees where the key says ``_deg``; colours RGB 0..1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from paddysim.scenario.loader import Scenario
from paddysim.scenario.schema import validate
from paddysim.util.rng import stream

MOUNT_FORWARD = 1.72  # m: camera ahead of the rear axle (CameraConfig.mount_forward)

RANGES: dict[str, object] = {
    "actors_per_episode": [1, 5],
    "buffalo_share": 0.35,
    "distance_m": [3.0, 40.0],
    "farmer_height_m": [1.5, 1.85],
    "farmer_hat_probability": 0.6,
    "buffalo_shoulder_m": [1.3, 1.5],
    "colour_jitter": [0.8, 1.2],
    "farmer_postures": ["stand", "walk", "squat", "bend"],
    "buffalo_postures": ["stand", "walk", "graze"],
    "occluding_pair_probability": 0.3,
    "frame_edge_probability": 0.2,
    "frame_edge_offset": [-1.0, 0.7],
    "camera_height_m": [1.0, 1.6],
    "camera_pitch_deg": [8.0, 18.0],
    "camera_hfov_deg": [58.0, 66.0],
    "sun_elevation_deg": [15.0, 85.0],
    "sun_azimuth_deg": [0.0, 360.0],
    "sun_intensity": [0.65, 1.3],
    "overcast": [0.0, 1.0],
    "water_turbidity": [0.2, 0.95],
    "reflections_probability": 0.75,
    "ripples_probability": 0.7,
    "ripple_px": [0.5, 3.0],
    "seedling_height_low_m": [0.08, 0.28],
    "seedling_height_span_m": [0.04, 0.15],
    "machine_speed_mps": [0.0, 0.9],
    "frame_interval_s": [0.3, 0.8],
    "warmup_s": [0.0, 1.5],
}

_SKY_CLEAR = (np.array([0.33, 0.52, 0.88]), np.array([0.78, 0.85, 0.95]))
_SKY_OVERCAST = (np.array([0.68, 0.70, 0.73]), np.array([0.84, 0.84, 0.84]))
_SKY_DUSK_HORIZON = np.array([0.95, 0.78, 0.58])
_WATER = np.array([[0.42, 0.36, 0.25], [0.30, 0.36, 0.26], [0.35, 0.37, 0.38],
                   [0.36, 0.35, 0.26]])
_SEEDLING_YOUNG, _SEEDLING_MATURE = np.array([0.47, 0.64, 0.24]), np.array([0.2, 0.45, 0.14])


@dataclass(frozen=True)
class EpisodePlan:
    """Everything drawn for one episode: the scenario (validated), the sky and ripple
    settings the camera's image effects get, per-actor colour gains (actor id → RGB
    factors), the brightness from the sun's intensity, and the frame timing (steps)."""

    index: int
    scenario: Scenario
    sky_zenith: tuple[float, float, float]
    sky_horizon: tuple[float, float, float]
    ripple_px: float
    colour_gain: dict[int, tuple[float, float, float]]
    sun_intensity: float
    warmup_steps: int
    steps_per_frame: int


def _u(rng: np.random.Generator, key: str) -> float:
    lo, hi = RANGES[key]  # type: ignore[misc]
    return float(rng.uniform(lo, hi))


def _rgb(v: np.ndarray) -> list[float]:
    return [round(float(c), 4) for c in np.clip(v, 0.0, 1.0)]


def _distance(rng: np.random.Generator, span: list[float] | None = None) -> float:
    """``span`` (default RANGES' 3–40 m): half uniform, half log-uniform (more near,
    large boxes)."""
    lo, hi = span or RANGES["distance_m"]  # type: ignore[misc]
    if rng.random() < 0.5:
        return float(rng.uniform(lo, hi))
    return float(lo * (hi / lo) ** rng.random())


def _place(rng: np.random.Generator, placed: list[tuple[float, float]], half_fov: float,
           min_in_path: float, half_width: float, distance_span: list[float] | None = None
           ) -> tuple[float, float]:
    """(ahead of the camera, left) m for a new actor ``half_width`` m wide (about):
    behind an earlier one so that they overlap, across the frame edge, or anywhere."""
    r = rng.random()
    if placed and r < RANGES["occluding_pair_probability"]:  # type: ignore[operator]
        d0, l0 = placed[int(rng.integers(len(placed)))]
        d = min(d0 + float(rng.uniform(0.6, 5.0)), 44.0)
        return d, l0 * d / d0 + float(rng.uniform(-0.8, 0.8))
    d = _distance(rng, distance_span)
    edge = float(np.tan(half_fov)) * d
    if r > 1.0 - RANGES["frame_edge_probability"]:  # type: ignore[operator]
        # the centre from one half width inside to 0.7 half widths outside the edge
        offset = _u(rng, "frame_edge_offset") * half_width
        return d, float(rng.choice([-1.0, 1.0]) * (edge + offset))
    left = float(rng.uniform(-0.9, 0.9)) * edge
    if abs(left) < 2.0 and d < min_in_path:  # keep the machine from driving through it
        d = min_in_path + float(rng.uniform(0.0, 3.0))
    return d, left


def _actor(rng: np.random.Generator, buffalo: bool, ahead: float, left: float) -> dict:
    """One farmer or buffalo with looks overrides, a posture and a motion script."""
    spec: dict = {"kind": "buffalo" if buffalo else "farmer", "start": [ahead, left],
                  "heading": round(float(rng.uniform(-180, 180)), 2)}
    if buffalo:
        spec["shoulder"] = round(_u(rng, "buffalo_shoulder_m"), 3)
        postures = RANGES["buffalo_postures"]
    else:
        spec["height"] = round(_u(rng, "farmer_height_m"), 3)
        spec["hat"] = bool(rng.random() < RANGES["farmer_hat_probability"])  # type: ignore[operator]
        postures = RANGES["farmer_postures"]
    posture = str(rng.choice(postures))  # type: ignore[arg-type]
    if posture == "walk":
        speed = float(rng.uniform(0.4, 1.3) if not buffalo else rng.uniform(0.3, 0.9))
        if rng.random() < 0.3:
            spec["script"] = [{"wander": {"radius": round(float(rng.uniform(2, 6)), 2),
                                          "for": 1000.0, "speed": round(speed, 3)}}]
        else:
            spec["script"] = []
            a, lf = ahead, left
            for _ in range(2):
                ang, dist = rng.uniform(0, 2 * np.pi), rng.uniform(2.0, 7.0)
                a, lf = a + dist * np.cos(ang), lf + dist * np.sin(ang)
                a = max(a, 2.5)
                spec["script"].append({"walk_to": [round(float(a), 3), round(float(lf), 3)],
                                       "speed": round(speed, 3)})
    else:
        spec["posture"] = posture
        spec["script"] = [{"posture": posture, "for": 1000.0}]
    return spec


def _sky(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    o = _u(rng, "overcast")
    zenith = (1 - o) * _SKY_CLEAR[0] + o * _SKY_OVERCAST[0]
    horizon = (1 - o) * _SKY_CLEAR[1] + o * _SKY_OVERCAST[1]
    if rng.random() < 0.15:  # low sun: a warm horizon
        horizon = 0.5 * horizon + 0.5 * _SKY_DUSK_HORIZON
    return (np.clip(zenith + rng.uniform(-0.05, 0.05, 3), 0, 1),
            np.clip(horizon + rng.uniform(-0.04, 0.04, 3), 0, 1))


LOOKALIKE_RANGES: dict[str, object] = {
    "actors_per_episode": [3, 5],
    "distance_m": [3.0, 20.0],  # nearer: crops large enough to tell apart
    "farmer_build": [0.88, 1.12],
    "long_sleeves_probability": 0.5,
    "rolled_probability": 0.5,
    "socks_probability": 0.5,
    "buffalo_horns": [0.75, 1.25],
    "member_colour_jitter": [0.97, 1.03],
}


def _lookalike(rng: np.random.Generator, actors: list[dict],
               gains: dict[int, tuple[float, float, float]]) -> None:
    """Dress every farmer of the episode in one outfit (shirt, trousers, skin, hat) and
    give every buffalo one coat, with per-member colour gains within ±3 % of one group
    gain; what still tells them apart is height, build, sleeves, rolled trousers, socks
    and horns (drawn per member). Edits ``actors`` and ``gains`` in place."""
    from paddysim.world import buffalo, farmer

    pick = lambda seq: [float(c) for c in seq[int(rng.integers(len(seq)))]]  # noqa: E731
    outfit = {"shirt": pick(farmer.CLOTHES), "trousers": pick(farmer.CLOTHES),
              "skin": pick(farmer.SKIN_TONES)}
    hat = bool(rng.random() < RANGES["farmer_hat_probability"])  # type: ignore[operator]
    coat = {"hide": pick(buffalo.HIDE_COLOURS)}
    group_gain = {kind: rng.uniform(*RANGES["colour_jitter"], 3)  # type: ignore[misc]
                  for kind in ("farmer", "buffalo")}
    r = LOOKALIKE_RANGES
    for i, spec in enumerate(actors):
        if spec["kind"] == "farmer":
            spec["hat"] = hat
            spec["looks"] = {**outfit,
                             "sleeves": "long" if rng.random() < r["long_sleeves_probability"]
                             else "short",  # type: ignore[operator]
                             "rolled": bool(rng.random() < r["rolled_probability"]),  # type: ignore[operator]
                             "build": round(float(rng.uniform(*r["farmer_build"])), 3)}  # type: ignore[misc]
        else:
            spec["looks"] = {**coat,
                             "socks": bool(rng.random() < r["socks_probability"]),  # type: ignore[operator]
                             "horns": round(float(rng.uniform(*r["buffalo_horns"])), 3)}  # type: ignore[misc]
        member = group_gain[spec["kind"]] * rng.uniform(*r["member_colour_jitter"], 3)  # type: ignore[misc]
        gains[i + 1] = tuple(round(float(g), 4) for g in member)


def plan_episode(seed: int, index: int, frames: int, width: int, height: int,
                 lookalikes: bool = False) -> EpisodePlan:
    """Draw episode ``index`` of a dataset with ``seed``: ``frames`` frames of
    ``width`` x ``height`` px. With ``lookalikes`` the episode holds 3–5 actors and the
    ones of a class look alike (:func:`_lookalike`, from its own stream); they stand
    nearer (LOOKALIKE_RANGES' distances), so crops are large enough to tell apart."""
    rng = stream(seed, f"episode-{index}")
    elev, azim = np.radians(_u(rng, "sun_elevation_deg")), np.radians(_u(rng, "sun_azimuth_deg"))
    sun = [float(np.cos(elev) * np.cos(azim)), float(np.cos(elev) * np.sin(azim)),
           float(np.sin(elev))]
    weights = rng.dirichlet(np.ones(len(_WATER)) * 0.7)
    water = weights @ _WATER + rng.uniform(-0.03, 0.03, 3)
    low = _u(rng, "seedling_height_low_m")
    span = _u(rng, "seedling_height_span_m")
    growth = float(rng.random())
    seedling = (1 - growth) * _SEEDLING_YOUNG + growth * _SEEDLING_MATURE + \
        rng.uniform(-0.04, 0.04, 3)
    reflections = bool(rng.random() < RANGES["reflections_probability"])  # type: ignore[operator]
    ripples = bool(rng.random() < RANGES["ripples_probability"])  # type: ignore[operator]
    hfov = _u(rng, "camera_hfov_deg")
    cam = {"width": width, "height": height, "hfov_deg": round(hfov, 3),
           "mount_height": round(_u(rng, "camera_height_m"), 4),
           "pitch_deg": round(_u(rng, "camera_pitch_deg"), 4)}
    speed = _u(rng, "machine_speed_mps") if rng.random() > 0.2 else 0.0
    dt = 0.02
    steps_per_frame = int(round(_u(rng, "frame_interval_s") / dt))
    warmup_steps = int(round(_u(rng, "warmup_s") / dt)) + 1
    duration = (warmup_steps + steps_per_frame * frames) * dt
    min_in_path = 3.0 + speed * duration
    half_fov = np.radians(hfov) / 2
    lo, hi = (LOOKALIKE_RANGES if lookalikes else RANGES)["actors_per_episode"]  # type: ignore[misc]
    n_actors = int(rng.integers(lo, hi + 1))
    placed: list[tuple[float, float]] = []
    actors = []
    for _ in range(n_actors):
        buffalo = bool(rng.random() < RANGES["buffalo_share"])  # type: ignore[operator]
        d, left = _place(rng, placed, half_fov, min_in_path, 0.9 if buffalo else 0.3,
                         LOOKALIKE_RANGES["distance_m"] if lookalikes else None)  # type: ignore[arg-type]
        placed.append((d, left))
        actors.append(_actor(rng, buffalo, round(d + MOUNT_FORWARD, 3), round(left, 3)))
    raw = {
        "description": f"dataset episode {index}",
        "seed": int(rng.integers(2**31 - 1)),
        "duration": round(duration + 1.0, 3), "time_step": dt,
        "camera": cam,
        "field": {"size": [90.0, 70.0], "turbidity": round(_u(rng, "water_turbidity"), 4),
                  "water_rgb": _rgb(water), "seedling_height": [round(low, 4),
                                                                round(low + span, 4)],
                  "seedling_rgb": _rgb(seedling), "reflections": reflections,
                  "ripples": ripples},
        "sun": {"direction": [round(c, 5) for c in sun]},
        "transplanter": {"speed": round(speed, 4), "start_pass": int(rng.integers(1, 22)),
                         "start_along": round(float(rng.uniform(3.0, 12.0)), 3),
                         "passes": 40, "row_length": 80.0},
        "actors": actors,
    }
    zenith, horizon = _sky(rng)
    gains = {i + 1: tuple(round(float(g), 4) for g in rng.uniform(*RANGES["colour_jitter"], 3))
             for i in range(n_actors)}  # type: ignore[misc]
    if lookalikes:
        _lookalike(stream(seed, f"lookalikes-{index}"), actors, gains)
    scenario = Scenario(f"dataset-{index}", __file__, validate(raw, "dataset generator", {}))
    return EpisodePlan(index=index, scenario=scenario, sky_zenith=tuple(zenith.tolist()),
                       sky_horizon=tuple(horizon.tolist()), ripple_px=_u(rng, "ripple_px"),
                       colour_gain=gains, sun_intensity=_u(rng, "sun_intensity"),
                       warmup_steps=warmup_steps, steps_per_frame=steps_per_frame)
