"""Procedural triangle meshes (vertices, normals, indices) for bodies and seedlings.

All meshes are in a part's local frame, metres, with the long axis along +z and the centre
at the origin, so that a mirrored copy (z negated) is the same shape for symmetric parts.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh: vertices (V, 3) m, unit normals (V, 3), indices (T*3,) int."""

    vertices: np.ndarray
    normals: np.ndarray
    indices: np.ndarray

    def mirrored(self) -> Mesh:
        """The mesh reflected in its local z = 0 plane (winding reversed to stay outward)."""
        flip = np.array([1.0, 1.0, -1.0])
        tri = self.indices.reshape(-1, 3)[:, ::-1].reshape(-1)
        return Mesh(self.vertices * flip, self.normals * flip, tri.copy())

    def scaled(self, scale: np.ndarray) -> Mesh:
        """Scale the vertices per axis (normals re-normalised for the ellipsoid case)."""
        scale = np.asarray(scale, dtype=float)
        normals = self.normals / scale
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        return Mesh(self.vertices * scale, normals, self.indices)


@functools.lru_cache(maxsize=1024)
def capsule(radius: float, length: float, segments: int = 12, rings: int = 3) -> Mesh:
    """A capsule along z: a cylinder of ``length`` m capped by hemispheres of ``radius`` m.

    ``length`` = 0 gives a sphere. Vertices: segments x (2 * rings + 2) + 2 poles.
    Cached (every episode reset rebuilds the same bodies): the arrays are read-only.
    """
    half = length / 2.0
    phis = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    # latitude rings from the top pole down: upper cap rings, then lower cap rings
    lats_top = np.linspace(np.pi / 2, 0.0, rings + 1)[1:]
    lats_bottom = np.linspace(0.0, -np.pi / 2, rings + 1)[:-1]
    ring_lats = np.concatenate([lats_top, lats_bottom])
    ring_offsets = np.concatenate([np.full(rings, half), np.full(rings, -half)])
    verts = [np.array([0.0, 0.0, half + radius])]
    norms = [np.array([0.0, 0.0, 1.0])]
    for lat, off in zip(ring_lats, ring_offsets, strict=True):
        n = np.stack([np.cos(lat) * np.cos(phis), np.cos(lat) * np.sin(phis),
                      np.full_like(phis, np.sin(lat))], axis=1)
        verts.extend(n * radius + np.array([0.0, 0.0, off]))
        norms.extend(n)
    verts.append(np.array([0.0, 0.0, -half - radius]))
    norms.append(np.array([0.0, 0.0, -1.0]))
    n_rings = len(ring_lats)
    tris: list[tuple[int, int, int]] = []
    for s in range(segments):  # top fan
        tris.append((0, 1 + s, 1 + (s + 1) % segments))
    for r in range(n_rings - 1):
        a0, b0 = 1 + r * segments, 1 + (r + 1) * segments
        for s in range(segments):
            s1 = (s + 1) % segments
            tris.append((a0 + s, b0 + s, b0 + s1))
            tris.append((a0 + s, b0 + s1, a0 + s1))
    bottom = 1 + n_rings * segments
    last = 1 + (n_rings - 1) * segments
    for s in range(segments):
        tris.append((bottom, last + (s + 1) % segments, last + s))
    return _read_only(
        Mesh(np.asarray(verts), np.asarray(norms), np.asarray(tris, dtype=np.int64).ravel()))


def _read_only(mesh: Mesh) -> Mesh:
    for a in (mesh.vertices, mesh.normals, mesh.indices):
        a.setflags(write=False)
    return mesh


def cone(radius: float, height: float, segments: int = 16) -> Mesh:
    """A closed cone (a conical hat): base disc at z = -height/2, apex at +height/2."""
    phis = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    rim = np.stack([radius * np.cos(phis), radius * np.sin(phis),
                    np.full_like(phis, -height / 2)], axis=1)
    slope = radius / height
    side_n = np.stack([np.cos(phis), np.sin(phis), np.full_like(phis, slope)], axis=1)
    side_n /= np.linalg.norm(side_n, axis=1, keepdims=True)
    apex = np.array([[0.0, 0.0, height / 2]])
    centre = np.array([[0.0, 0.0, -height / 2]])
    # side: apex copies per segment for smooth normals; base: its own rim copy (down normals)
    verts = np.concatenate([np.repeat(apex, segments, 0), rim, rim, centre])
    norms = np.concatenate([side_n, side_n, np.tile([0.0, 0.0, -1.0], (segments + 1, 1))])
    tris = []
    for s in range(segments):
        s1 = (s + 1) % segments
        tris.append((s, segments + s, segments + s1))
        tris.append((3 * segments, 2 * segments + s1, 2 * segments + s))
    return Mesh(verts, norms, np.asarray(tris, dtype=np.int64).ravel())


def box_corners(half_extents: np.ndarray) -> np.ndarray:
    """The 8 corners (8, 3) of a box with the given half extents (m)."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    return signs * np.asarray(half_extents, dtype=float)


PREFIX = "paddysim-meshes-"  # + process id + "-" + mkdtemp's suffix


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process: alive, and not ours to clean
        return True
    return True


def remove_orphans(folder: Path) -> list[str]:
    """Remove mesh folders in ``folder`` whose process no longer runs; their names."""
    import shutil

    removed = []
    for path in folder.glob(f"{PREFIX}*"):
        pid_text = path.name[len(PREFIX):].split("-", 1)[0]
        if not pid_text.isdigit() or _alive(int(pid_text)) or not path.is_dir():
            continue
        shutil.rmtree(path, ignore_errors=True)
        removed.append(path.name)
    return removed


class ObjCache:
    """Meshes written once as Wavefront OBJ files in a private temporary folder.

    PyBullet's EGL renderer draws file meshes only (inline ``vertices=`` meshes are
    silently skipped), so every procedural mesh goes through here; identical meshes
    share a file. The folder is removed when the process exits; a process that ends
    without its exit handlers (a pool worker, a killed sweep worker) leaves its folder,
    which the next process to make one removes (the folder's name holds its process id).
    """

    _dir: str | None = None
    _paths: dict[bytes, str] = {}

    @classmethod
    def path(cls, mesh: Mesh) -> str:
        import atexit
        import hashlib
        import shutil
        import tempfile

        key = hashlib.sha1(mesh.vertices.tobytes() + mesh.indices.tobytes()).digest()
        if key in cls._paths:
            return cls._paths[key]
        if cls._dir is None:
            remove_orphans(Path(tempfile.gettempdir()))
            cls._dir = tempfile.mkdtemp(prefix=f"{PREFIX}{os.getpid()}-")
            atexit.register(shutil.rmtree, cls._dir, True)
        path = f"{cls._dir}/{key.hex()}.obj"
        faces = mesh.indices.reshape(-1, 3) + 1
        # one %-format per block: the same text as per-line f-strings, ~3x faster
        v, n = mesh.vertices.reshape(-1, 3), mesh.normals.reshape(-1, 3)
        text = ("v %.5f %.5f %.5f\n" * len(v)) % tuple(v.ravel().tolist())
        text += ("vn %.4f %.4f %.4f\n" * len(n)) % tuple(n.ravel().tolist())
        text += ("f %d//%d %d//%d %d//%d\n" * len(faces)) % tuple(
            np.repeat(faces.ravel(), 2).tolist())
        with open(path, "w", encoding="ascii") as fh:
            fh.write(text or "\n")
        cls._paths[key] = path
        return path


def boxes(centres: np.ndarray, halves: np.ndarray) -> Mesh:
    """Many axis-aligned boxes (N, 3) centres and half extents, merged into one mesh with
    flat per-face normals (24 vertices, 12 triangles per box)."""
    faces = []  # (normal, 4 corner sign patterns, counter-clockwise seen from outside)
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, v = [a for a in range(3) if a != axis]
            quad = []
            for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                c = np.zeros(3)
                c[axis], c[u], c[v] = sign, su, sv
                quad.append(c)
            if (sign > 0) != (axis == 1):  # keep every face's winding outward
                quad = quad[::-1]
            n = np.zeros(3)
            n[axis] = sign
            faces.append((n, np.array(quad)))
    verts, norms, idx = [], [], []
    for centre, half in zip(np.asarray(centres, float), np.asarray(halves, float), strict=True):
        for n, quad in faces:
            base = len(verts)
            verts.extend(centre + quad * half)
            norms.extend([n] * 4)
            idx.extend([base, base + 1, base + 2, base, base + 2, base + 3])
    return Mesh(np.asarray(verts), np.asarray(norms), np.asarray(idx, dtype=np.int64))
