"""Ground truth for every frame, from the segmentation mask and the bodies' geometry.

Per actor: the **visible box** (pixels of the actor actually seen: the water covers both
the submerged legs and the mirrored copy, so reflections never count), the **amodal box**
(the projection of the whole body above the water surface), the **visibility** (seen
pixels / silhouette pixels, so occlusion by other bodies and the image border both lower
it), the **truncation** (share of the silhouette outside the image), the distance from the
camera (m) and the ground position (x, y) in the field frame (m).

Boxes are float pixels x1, y1, x2, y2 with (0, 0) the top-left corner of the image.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import cv2
import numpy as np

from paddysim.sensors.camera import Frame, project
from perception import CLASS_NAMES

_SUBPIXEL = 4  # fillConvexPoly fractional bits


@dataclass
class GroundTruth:
    """One actor in one frame (see the module docstring for the fields' meaning)."""

    frame: int  # from 1, as in MOTChallenge files
    actor_id: int
    class_name: str
    visible_box: tuple[float, float, float, float] | None
    amodal_box: tuple[float, float, float, float] | None
    visibility: float
    truncation: float
    visible_pixels: int
    distance: float
    ground_xy: tuple[float, float]
    velocity: tuple[float, float]
    posture: str

    @property
    def class_id(self) -> int:
        """0 = person, 1 = water_buffalo (model indices)."""
        return CLASS_NAMES.index(self.class_name)

    @property
    def box(self) -> tuple[float, float, float, float] | None:
        """The box a detector should find: the visible one, else the amodal one."""
        return self.visible_box if self.visible_box is not None else self.amodal_box

    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> GroundTruth:
        """The inverse of :meth:`to_json` (a ``gt.jsonl`` line, parsed); KeyError or
        TypeError on a record that lacks or mistypes a field."""
        values = {f: data[f] for f in cls.__dataclass_fields__}
        for key in ("visible_box", "amodal_box", "ground_xy", "velocity"):
            if values[key] is not None:
                values[key] = tuple(values[key])
        return cls(**values)


def actor_map(seg: np.ndarray, uid_to_actor: np.ndarray) -> np.ndarray:
    """Segmentation (H, W) of object ids → actor index per pixel (H, W) int32, -1 none.

    The mask holds ``uid + ((link + 1) << 24)`` per pixel, -1 where nothing was drawn; the
    low 24 bits are the uid, and -1's (0xFFFFFF), like any uid past the table (seedling
    tiles made after it), lands on the table's last entry, which is -1."""
    uid = np.bitwise_and(seg, 0xFFFFFF)
    np.minimum(uid, len(uid_to_actor) - 1, out=uid)
    return uid_to_actor[uid]


def actor_pixels(amap: np.ndarray, n_actors: int) -> tuple[np.ndarray, list]:
    """Pixels seen of each actor (n_actors,) and each one's visible box (x1, y1, x2, y2,
    integer pixel edges: the columns and rows it covers, end exclusive) or None, from an
    actor map (H, W). Works on the actors' pixels only (a few thousand), not the image."""
    flat = amap.ravel()
    where = np.flatnonzero(flat >= 0)  # row-major: rows come sorted
    labels = flat[where]
    counts = np.bincount(labels, minlength=n_actors)[:n_actors]
    rows, cols = np.divmod(where, amap.shape[1])
    boxes: list = []
    for i in range(n_actors):
        if not counts[i]:
            boxes.append(None)
            continue
        mine = labels == i
        r, c = rows[mine], cols[mine]
        boxes.append((float(c.min()), float(r[0]), float(c.max() + 1), float(r[-1] + 1)))
    return counts, boxes


def _silhouette(uv: np.ndarray, part: np.ndarray, n_parts: int, width: int, height: int
                ) -> tuple[int, int]:
    """Rasterise the convex hull of each part's projected points; returns
    (pixels in total, pixels inside the image)."""
    x0, y0 = np.floor(uv.min(axis=0)).astype(int) - 1
    x1, y1 = np.ceil(uv.max(axis=0)).astype(int) + 1
    # bound the canvas: a body filling many image widths is clipped (visibility ~ 0 anyway)
    x0, y0 = max(x0, -2 * width), max(y0, -2 * height)
    x1, y1 = min(x1, 3 * width), min(y1, 3 * height)
    if x1 <= x0 or y1 <= y0:
        return 0, 0
    canvas = np.zeros((y1 - y0, x1 - x0), np.uint8)
    scale = 1 << _SUBPIXEL
    for k in range(n_parts):
        pts = uv[part == k]
        if len(pts) < 3:
            continue
        fixed = np.round((pts - [x0 + 0.5, y0 + 0.5]) * scale).astype(np.int32)
        hull = cv2.convexHull(fixed)
        cv2.fillConvexPoly(canvas, hull, 1, lineType=cv2.LINE_8, shift=_SUBPIXEL)
    total = int(np.count_nonzero(canvas))
    ix0, iy0 = max(0, -x0), max(0, -y0)
    ix1, iy1 = min(canvas.shape[1], width - x0), min(canvas.shape[0], height - y0)
    inside = int(np.count_nonzero(canvas[iy0:iy1, ix0:ix1])) if ix1 > ix0 and iy1 > iy0 else 0
    return total, inside


def compute(frame: Frame, actors: list, uid_to_actor: np.ndarray) -> list[GroundTruth]:
    """Ground truth of every actor that projects into ``frame`` (visible or not)."""
    h, w = frame.seg.shape
    amap = actor_map(frame.seg, uid_to_actor)
    counts, boxes = actor_pixels(amap, len(actors))
    cam_pos = frame.world_from_camera[:3, 3]
    out: list[GroundTruth] = []
    for i, actor in enumerate(actors):
        pts, part = actor.body.above_water()
        if not len(pts):
            continue
        uv, z = project(frame.K, frame.world_from_camera, pts)
        front = z > 0.05
        if not front.any():
            continue
        uv, part = uv[front], part[front]
        ax1, ay1 = uv.min(axis=0)
        ax2, ay2 = uv.max(axis=0)
        if ax2 <= 0 or ay2 <= 0 or ax1 >= w or ay1 >= h:
            continue  # entirely outside the image
        total, inside = _silhouette(uv, part, len(actor.body.parts), w, h)
        seen = int(counts[i])
        visible_box = boxes[i] if seen else None
        amodal = (float(ax1), float(ay1), float(ax2), float(ay2))
        visibility = min(1.0, seen / total) if total else 0.0
        truncation = 1.0 - inside / total if total else 1.0
        ground = np.array([actor.motion.x, actor.motion.y, 0.0])
        out.append(GroundTruth(
            frame=frame.index + 1, actor_id=actor.actor_id, class_name=actor.class_name,
            visible_box=visible_box, amodal_box=amodal, visibility=round(visibility, 4),
            truncation=round(truncation, 4), visible_pixels=seen,
            distance=round(float(np.linalg.norm(ground - cam_pos)), 3),
            ground_xy=(round(float(actor.motion.x), 4), round(float(actor.motion.y), 4)),
            velocity=tuple(round(float(v), 4) for v in actor.motion.velocity),
            posture=actor.motion.posture))
    return out
