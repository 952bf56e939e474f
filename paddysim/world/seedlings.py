"""Rice seedling meshes per field tile, at three levels of detail.

A hill (a clump of seedlings) is 3 crossed blades (detailed) or one blade (coarse); each
blade is a double-sided triangle. Far away, where a blade is under a pixel wide and the
rows merge into lines, a row is one ragged green ribbon (``row_ribbons``). A tile holds
every hill of a patch of rows in one mesh (one draw call); tiles share a few prototype
meshes, so building a 50 m field is quick. On this renderer triangles cost even off
screen, so the far level matters most.
"""

from __future__ import annotations

import numpy as np

from paddysim.world.meshes import Mesh

ROW_SPACING = 0.30  # m between rows
HILL_SPACING = 0.15  # m between hills along a row
MAX_LEAN = 0.45  # a blade's tip leans sideways by up to this fraction of its height


def tile_mesh(rng: np.random.Generator, tile: tuple[float, float], height: tuple[float, float],
              blades: int) -> Mesh:
    """All hills of one ``tile`` = (x, y) m patch (origin at its south-west corner),
    ``blades`` per hill.

    Heights are uniform in ``height`` (m); blades lean randomly by up to ~25 degrees.
    """
    xs = np.arange(HILL_SPACING / 2, tile[0], HILL_SPACING)
    ys = np.arange(ROW_SPACING / 2, tile[1] - 1e-6, ROW_SPACING)
    gx, gy = np.meshgrid(xs, ys)
    base = np.stack([gx.ravel(), gy.ravel()], axis=1)
    base += rng.normal(0.0, 0.012, base.shape)  # transplanting is not perfectly regular
    n = len(base) * blades
    roots = np.repeat(base, blades, axis=0)
    h = rng.uniform(*height, n)
    az = rng.uniform(0, np.pi, n) if blades == 1 else \
        (np.tile(np.arange(blades) * np.pi / blades, len(base)) + rng.uniform(0, 0.6, n))
    lean = rng.uniform(-MAX_LEAN, MAX_LEAN, n)
    half_w = 0.018 + 0.01 * rng.random(n)
    dx, dy = np.cos(az), np.sin(az)
    tip = np.stack([roots[:, 0] + lean * h * dy, roots[:, 1] - lean * h * dx, h], axis=1)
    left = np.stack([roots[:, 0] - half_w * dx, roots[:, 1] - half_w * dy, np.zeros(n)], 1)
    right = np.stack([roots[:, 0] + half_w * dx, roots[:, 1] + half_w * dy, np.zeros(n)], 1)
    # the base sits a little under water so that no gap shows at the waterline
    left[:, 2] = right[:, 2] = -0.02
    verts = np.stack([left, right, tip], axis=1)  # (n, 3, 3)
    normal = np.stack([dy, -dx, np.full(n, 0.35)], axis=1)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    front = verts.reshape(-1, 3)
    back = verts[:, ::-1].reshape(-1, 3)
    normals = np.concatenate([np.repeat(normal, 3, 0), np.repeat(-normal * [1, 1, -1], 3, 0)])
    vertices = np.concatenate([front, back])
    return Mesh(vertices, normals, np.arange(len(vertices), dtype=np.int64))


RIBBON_SEGMENT = 0.6  # m along a row per ribbon quad


def row_ribbons(rng: np.random.Generator, tile: tuple[float, float],
                height: tuple[float, float]) -> Mesh:
    """Each row of a ``tile`` = (x, y) m patch as one vertical, double-sided ribbon along x
    whose ragged top edge rises to 0.6-0.9 of a seedling's height (a far row shows its
    blades' dense lower part; its sparse tips are under a pixel). 8 triangles per
    ``RIBBON_SEGMENT`` m of row."""
    ys = np.arange(ROW_SPACING / 2, tile[1] - 1e-6, ROW_SPACING)
    n_seg = max(1, int(np.ceil(tile[0] / RIBBON_SEGMENT)))
    xs = np.linspace(0.0, tile[0], n_seg + 1)
    quads = []
    for y in ys:
        top = rng.uniform(0.6, 0.9, n_seg + 1) * rng.uniform(*height, n_seg + 1)
        for k in range(n_seg):
            x0, x1 = xs[k], xs[k + 1]
            quads.append([[x0, y, -0.02], [x1, y, -0.02], [x1, y, top[k + 1]], [x0, y, top[k]]])
    q = np.array(quads, float).reshape(-1, 4, 3)
    front = q[:, [0, 1, 2, 0, 2, 3]]  # two triangles per quad, facing -y
    back = front[:, ::-1]
    # normals lean up like the blades', so that far rows shade like near ones
    n_front = np.array([0.0, -1.0, 0.35]) / np.hypot(1.0, 0.35)
    n_back = n_front * [1, -1, 1]
    vertices = np.concatenate([front.reshape(-1, 3), back.reshape(-1, 3)])
    normals = np.concatenate([np.tile(n_front, (front.size // 3, 1)),
                              np.tile(n_back, (back.size // 3, 1))])
    return Mesh(vertices, normals, np.arange(len(vertices), dtype=np.int64))
