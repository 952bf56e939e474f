"""The trials of a detection-area map and the scenes (rendered sequences) that hold them.

Every (target, cell) pair gets ``trials`` trials, each with seeded variations drawn in a
fixed order from one generator: an offset within the cell, a heading (any, for a still
target; across the lane, for a walker), a gait phase; the look (which actor of the
pool) and the camera's jitter come with the scene. Trials are packed into scenes first
fit: a trial joins the first scene where its predicted image box, grown by a margin, meets
no other's, so that every target in a frame is seen, detected and scored on its own. A
trial whose predicted box lies outside the image is not rendered at all (it cannot be
seen: a miss by construction, counted as such).

Predicted boxes project the cuboid that bounds the body in the trial's heading (see
:mod:`paddysim.hazard.targets`), over the trial's whole path, through the camera of the
still machine; the margin covers what the camera jitter's roll can change between two
boxes of a frame (its pitch moves them all alike) and a few pixels more. The run counts
the frames in which two targets' true boxes met anyway
(``frames_with_overlapping_targets``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from paddysim.envs.geometry import FRONT, camera_pose
from paddysim.hazard.grid import Grid
from paddysim.hazard.targets import HEADING_SPREAD, PLACEMENTS, Target
from paddysim.sensors.camera import CameraConfig, project
from paddysim.util.rng import stream
from paddysim.world.seedlings import ROW_SPACING

__all__ = ["PLACEMENTS", "Scene", "Settings", "Trial", "draw_trials", "pack",
           "predicted_boxes", "snap_lateral"]

# the edges between the 16 corners of the two cuboids at a trial's path ends, ordered
# (end, a, b, z) as in predicted_boxes: each cuboid's 12 and the 8 that join the two
_CORNERS = [(e, a, b, z) for e in (0, 1) for a in (0, 1) for b in (0, 1) for z in (0, 1)]
_EDGES = np.array([(i, j) for i, ci in enumerate(_CORNERS) for j, cj in enumerate(_CORNERS)
                   if i < j and sum(u != v for u, v in zip(ci, cj, strict=True)) == 1])
_SAMPLES = np.linspace(0.0, 1.0, 9)


@dataclass(frozen=True)
class Settings:
    """What a map is made of (see ``paddysim detection-area --help`` for each)."""

    grid: Grid
    targets: tuple[Target, ...]
    trials: int = 4
    frames: int = 3
    seed: int = 0
    offset: float = 0.3  # share of a cell: the trial's offset from its centre, at most
    placement: str = "free"
    jitter_deg: float = 0.5  # camera pitch and roll jitter, RMS degrees
    min_iou: float = 0.5
    pool: tuple[int, int] = (12, 6)  # farmers, buffaloes in the world (the looks)
    max_per_scene: int = 16


@dataclass(frozen=True)
class Trial:
    """One trial: ``target`` and ``cell`` indices, its number ``k`` in the cell, and its
    root position (machine frame: x ahead of the rear axle, y left; m) and heading (rad,
    from the machine's) at the sequence's first frame."""

    index: int
    target: int
    cell: tuple[int, int]
    k: int
    x: float
    y: float
    heading: float
    phase: float  # m walked before the sequence (the gait's phase)


@dataclass
class Scene:
    """Trials rendered together over ``frames`` frames."""

    index: int
    trials: list[int]


def snap_lateral(y: float, placement: str) -> float:
    """``y`` (m, left of the machine's centre line) moved onto the nearest seedling row
    (``row``: the rows lie at odd multiples of half the row spacing), the nearest middle
    between two rows (``between``), or left as it is (``free``)."""
    if placement == "row":
        return (math.floor(y / ROW_SPACING) + 0.5) * ROW_SPACING
    if placement == "between":
        return round(y / ROW_SPACING) * ROW_SPACING
    return y


def draw_trials(settings: Settings, rate: float) -> list[Trial]:
    """Every trial of the map, targets outermost, then cells, then trial numbers."""
    rng = stream(settings.seed, "detection-area-trials")
    grid, span = settings.grid, (settings.frames - 1) / rate  # s the sequence lasts
    out: list[Trial] = []
    for ti, target in enumerate(settings.targets):
        for cell in grid.cells():
            cx, cy = grid.centre(*cell)
            for k in range(settings.trials):
                dx, dy = rng.uniform(-1.0, 1.0, 2) * settings.offset * grid.cell
                side, spread, heading_any, phase = rng.random(), rng.uniform(-1.0, 1.0), \
                    rng.uniform(-math.pi, math.pi), rng.uniform(0.0, 2.0)
                x, y = cx + dx, snap_lateral(cy + dy, settings.placement)
                if target.moving:
                    heading = (math.pi / 2 if side < 0.5 else -math.pi / 2) + \
                        spread * HEADING_SPREAD
                    half = 0.5 * target.speed * span  # the cell point is the path's middle
                    x -= half * math.cos(heading)
                    y -= half * math.sin(heading)
                else:
                    heading = heading_any
                out.append(Trial(len(out), ti, cell, k, FRONT + x, y, heading, phase))
    return out


def predicted_boxes(trials: list[Trial], targets: tuple[Target, ...], camera: CameraConfig,
                    frames: int, jitter_deg: float) -> np.ndarray:
    """``(N, 4)`` predicted image boxes x1, y1, x2, y2 (px), grown by the margin; NaN rows
    for trials outside the image."""
    K, pose = camera.intrinsics(), camera_pose(camera, np.zeros(2), 0.0)
    span = (frames - 1) / camera.rate
    # the jitter's largest swing (three sines of RMS sqrt(2/3) each) moves every box of a
    # frame alike in pitch; what may close a gap between two boxes is the roll turning
    # them about the image centre: at most the swing times their distance
    swing = math.radians(3 * math.sqrt(2.0 / 3.0) * jitter_deg)
    jitter_px = swing * 0.5 * math.hypot(camera.width, camera.height)
    out = np.full((len(trials), 4), np.nan)
    for n, t in enumerate(trials):
        target = targets[t.target]
        d = target.speed * span
        ends = [(t.x, t.y), (t.x + d * math.cos(t.heading), t.y + d * math.sin(t.heading))]
        c, s = math.cos(t.heading), math.sin(t.heading)
        corners = np.array([(ex + a * c - b * s, ey + a * s + b * c, z) for ex, ey in ends
                            for a in (-target.back, target.front)
                            for b in (-target.side, target.side) for z in (0.0, target.height)])
        # points along the cuboid's edges: the part in front of the camera bounds the box
        # (ground truth, too, takes only points more than 5 cm in front of it)
        pts = corners[_EDGES[:, 0], None, :] + _SAMPLES[None, :, None] * \
            (corners[_EDGES[:, 1], None, :] - corners[_EDGES[:, 0], None, :])
        uv, z = project(K, pose, pts.reshape(-1, 3))
        front = z > 0.05
        if not front.any():
            continue
        box = np.r_[uv[front].min(axis=0), uv[front].max(axis=0)]
        if box[2] <= 0 or box[3] <= 0 or box[0] >= camera.width or box[1] >= camera.height:
            continue
        w, hgt = box[2] - box[0], box[3] - box[1]
        grow = np.array([-1, -1, 1, 1]) * (3.0 + jitter_px / 2 + 0.05 * np.array([w, hgt, w, hgt]))
        out[n] = box + grow
    return out


def pack(trials: list[Trial], boxes: np.ndarray, targets: tuple[Target, ...],
         settings: Settings) -> list[Scene]:
    """First-fit packing of the trials with a box into scenes (see the module doc): at
    most ``pool`` farmers and buffaloes and ``max_per_scene`` trials in a scene, no two
    grown boxes overlapping."""
    cap = settings.max_per_scene
    kinds = np.array([0 if targets[t.target].kind == "farmer" else 1 for t in trials])
    limits = np.array(settings.pool)
    rows = [n for n in range(len(trials)) if not np.isnan(boxes[n, 0])]
    placed = np.full((64, cap, 4), np.nan)  # boxes of each scene (grown as needed)
    counts = np.zeros((64, 2), int)
    scenes: list[Scene] = []
    for n in rows:
        b = boxes[n]
        s_open = len(scenes)
        if s_open:
            p = placed[:s_open]
            # NaN compares False: empty slots never overlap
            hit = (p[..., 0] < b[2]) & (p[..., 2] > b[0]) & (p[..., 1] < b[3]) & (p[..., 3] > b[1])
            free = ~hit.any(axis=1) & (counts[:s_open, kinds[n]] < limits[kinds[n]]) & \
                (counts[:s_open].sum(axis=1) < cap)
            where = np.flatnonzero(free)
        else:
            where = np.zeros(0, int)
        if len(where):
            s = int(where[0])
        else:
            s = s_open
            scenes.append(Scene(s, []))
            if s == len(placed):
                placed = np.concatenate([placed, np.full_like(placed, np.nan)])
                counts = np.concatenate([counts, np.zeros_like(counts)])
        placed[s, len(scenes[s].trials)] = b
        counts[s, kinds[n]] += 1
        scenes[s].trials.append(n)
    return scenes
