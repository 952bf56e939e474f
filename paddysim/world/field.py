"""The flooded paddy field: water surface, earthen bunds, seedling rows, a tree line.

Layout: the field spans x in [0, size_x], y in [0, size_y] (m); the water surface is the
plane z = 0, semi-transparent so that mirrored bodies below it read as reflections (see
``body.py``). Planted rows are static over a run: the passes the machine finished before
the run started (south of its start row) and its own pass behind it. A tile is one pass
(4 rows, 1.2 m) wide and up to 4 m long: short tiles cull well.

Level of detail, by the tile centre's distance from the camera: three blades per hill
within ``detail_radius`` m, one blade per hill within ``coarse_radius`` m, one ribbon per
row beyond; tiles outside the camera's frustum are not in the scene at all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from paddysim.world import meshes, seedlings
from paddysim.world.bullet import p
from paddysim.world.frustum import Frustum
from paddysim.world.meshes import ObjCache

BACKGROUND_RGB = np.array([0.7, 0.7, 0.8])  # the EGL renderer's clear colour


@dataclass
class FieldConfig:
    """Field geometry and looks. Colours RGB 0..1; ``turbidity`` 0 (clear) … 1 (opaque)."""

    size: tuple[float, float] = (60.0, 60.0)
    water_rgb: tuple[float, float, float] = (0.36, 0.35, 0.26)
    turbidity: float = 0.55
    seedling_height: tuple[float, float] = (0.15, 0.30)
    seedling_rgb: tuple[float, float, float] = (0.32, 0.58, 0.2)
    tile: tuple[float, float] = (4.0, 1.2)  # m: along the rows (at most), across (one pass)
    detail_radius: float = 10.0
    coarse_radius: float = 20.0
    bund_height: float = 0.35
    bund_width: float = 0.6


def water_alpha(turbidity: float) -> float:
    """Opacity of the water plane: reflections fade as the water gets muddier."""
    return float(np.clip(0.5 + 0.4 * turbidity, 0.5, 0.95))


def water_plane_rgba(cfg: FieldConfig) -> list[float]:
    """The plane's RGBA chosen so that, blended over the clear colour, the water shows
    ``cfg.water_rgb``."""
    a = water_alpha(cfg.turbidity)
    rgb = np.clip((np.asarray(cfg.water_rgb) - (1 - a) * BACKGROUND_RGB) / a, 0.0, 1.0)
    return [*rgb.tolist(), a]


class Field:
    """Builds the field's bodies in ``client`` and keeps the seedling LOD current.

    Seedling tiles exist as PyBullet bodies only while the camera's frustum may hold them:
    every body costs the renderer a draw call and its triangles' vertex work even when out
    of view, so tiles outside are removed (a body is created again in about 0.3 ms).
    """

    def __init__(self, client: int, cfg: FieldConfig, rng: np.random.Generator,
                 planted: list[tuple[float, float, float, float]]) -> None:
        self.client, self.cfg = client, cfg
        kw = dict(physicsClientId=client)
        sx, sy = cfg.size
        water = p.createVisualShape(p.GEOM_BOX, halfExtents=[400, 400, 0.001],
                                    rgbaColor=water_plane_rgba(cfg), **kw)
        self.water_uid = p.createMultiBody(0, -1, water, [sx / 2, sy / 2, 0.0], **kw)
        self.bund_uids = self._bunds()
        self.scenery_uids = [self._tree_line(rng)]
        self._rng = rng
        self._shapes: dict[tuple, int] = {}
        origins, sizes, kinds = [], [], []
        for x0, y0, x1, y1 in planted:
            # whole passes across, equal lengths along that divide the region exactly
            nx = max(1, int(np.ceil((x1 - x0) / cfg.tile[0] - 1e-6)))
            ny = max(1, int(round((y1 - y0) / cfg.tile[1])))
            tx, ty = (x1 - x0) / nx, (y1 - y0) / ny
            for i in range(nx):
                for j in range(ny):
                    origins.append((x0 + i * tx, y0 + j * ty))
                    sizes.append((round(tx, 3), round(ty, 3)))
                    kinds.append(int(rng.integers(self.PROTOTYPES)))
        self._origins = np.array(origins, float).reshape(-1, 2)
        self._sizes = sizes
        self._centres = self._origins + np.array(sizes, float).reshape(-1, 2) / 2
        top = cfg.seedling_height[1]
        self._sphere_centres = np.column_stack([self._centres, np.full(len(origins), top / 2)])
        # blade tips lean out of their tile
        half = np.array(sizes, float).reshape(-1, 2) / 2 + seedlings.MAX_LEAN * top
        self._radius = np.sqrt((half ** 2).sum(axis=1) + (top / 2 + 0.02) ** 2)
        self._proto = np.array(kinds, int)
        self._level = np.zeros(len(origins), int)  # LEVELS: 0 absent ... 3 detailed
        self._uid = np.full(len(origins), -1, int)

    @property
    def tile_count(self) -> int:
        return len(self._origins)

    @property
    def live_tiles(self) -> int:
        return int((self._level > 0).sum())

    PROTOTYPES = 3  # distinct seedling layouts per tile size and level
    ABSENT, RIBBONS, COARSE, DETAILED = 0, 1, 2, 3

    def _shape(self, size: tuple[float, float], level: int, proto: int) -> int:
        """The visual shape of a tile (built on first use, then shared)."""
        key = (size, level, proto)
        if key not in self._shapes:
            rng = np.random.default_rng([int(self._rng.integers(2**31)), level, proto])
            if level == self.RIBBONS:
                mesh = seedlings.row_ribbons(rng, size, self.cfg.seedling_height)
            else:
                mesh = seedlings.tile_mesh(rng, size, self.cfg.seedling_height,
                                           1 if level == self.COARSE else 3)
            self._shapes[key] = p.createVisualShape(
                p.GEOM_MESH, fileName=ObjCache.path(mesh),
                rgbaColor=[*self.cfg.seedling_rgb, 1.0], physicsClientId=self.client)
        return self._shapes[key]

    def _bunds(self) -> list[int]:
        cfg, kw = self.cfg, dict(physicsClientId=self.client)
        sx, sy = cfg.size
        w, h = cfg.bund_width / 2, cfg.bund_height
        colour = [0.42, 0.33, 0.22, 1.0]
        uids = []
        for cx, cy, hx, hy in [(sx / 2, -w, sx / 2 + 2 * w, w), (sx / 2, sy + w, sx / 2 + 2 * w, w),
                               (-w, sy / 2, w, sy / 2), (sx + w, sy / 2, w, sy / 2)]:
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[hx, hy, h / 2 + 0.1],
                                      rgbaColor=colour, **kw)
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[hx, hy, h / 2 + 0.1], **kw)
            uids.append(p.createMultiBody(0, col, vis, [cx, cy, h / 2 - 0.1], **kw))
        return uids

    def _tree_line(self, rng: np.random.Generator) -> int:
        """Dark tree blocks far beyond the bunds (one merged mesh), so the horizon is
        not bare."""
        sx, sy = self.cfg.size
        centres, halves = [], []
        for _ in range(14):
            side = int(rng.integers(4))
            t = float(rng.uniform(-40, max(sx, sy) + 40))
            d = float(rng.uniform(60, 120))
            x, y = [(t, -d), (t, sy + d), (-d, t), (sx + d, t)][side]
            half = [float(rng.uniform(4, 12)), float(rng.uniform(4, 12)), float(rng.uniform(3, 6))]
            centres.append([x, y, half[2] - 0.1])
            halves.append(half)
        vis = p.createVisualShape(p.GEOM_MESH,
                                  fileName=ObjCache.path(meshes.boxes(np.array(centres),
                                                                      np.array(halves))),
                                  rgbaColor=[0.12, 0.26, 0.1, 1.0], physicsClientId=self.client)
        return p.createMultiBody(0, -1, vis, [0, 0, 0], physicsClientId=self.client)

    @property
    def static_uids(self) -> list[int]:
        return [self.water_uid, *self.bund_uids, *self.scenery_uids]

    def update_lod(self, camera_xy: np.ndarray, frustum: Frustum) -> None:
        """Put the tiles that ``frustum`` may see in the scene, at the level of detail of
        their distance (m) from the camera at ``camera_xy``; remove the others."""
        if not len(self._origins):
            return
        dist = np.hypot(*(self._centres - camera_xy).T)
        visible = frustum.spheres_visible(self._sphere_centres, self._radius)
        cfg = self.cfg
        level = np.where(dist < cfg.detail_radius, self.DETAILED,
                         np.where(dist < cfg.coarse_radius, self.COARSE, self.RIBBONS))
        level = np.where(visible, level, self.ABSENT)
        for i in np.nonzero(level != self._level)[0]:
            if self._uid[i] >= 0:
                p.removeBody(int(self._uid[i]), physicsClientId=self.client)
                self._uid[i] = -1
            if level[i]:
                shape = self._shape(self._sizes[i], int(level[i]), int(self._proto[i]))
                self._uid[i] = p.createMultiBody(0, -1, shape, [*self._origins[i], 0.0],
                                                 physicsClientId=self.client)
        self._level = level
