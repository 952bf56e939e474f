"""Kinematic bodies made of rigid parts, each with a mirrored copy under the water.

An actor (a farmer, a buffalo, the transplanter) is a set of parts — capsules, boxes,
ellipsoids, meshes — posed every step from a posture function. Each part is its own
PyBullet body (mass 0, moved with ``resetBasePositionAndOrientation``), which makes the
water reflection exact and cheap: the mirrored part sits at (x, y, -z) with rotation
M R M (M = diag(1, 1, -1)) and a darkened colour, under the semi-transparent water plane.
The segmentation mask sees the water over a mirrored part, so reflections never enter
the ground truth.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from paddysim.world import meshes
from paddysim.world.bullet import matrix_to_quaternion, mirror_quaternion, p
from paddysim.world.frustum import Frustum

HIDDEN_Z = -500.0  # where hidden parts wait (below everything, outside the frustum)


@dataclass
class Part:
    """One rigid part. ``kind`` is ``capsule`` (size = radius, length), ``ellipsoid``
    (size = semi-axes x, y, z), ``box`` (size = half extents) or ``mesh`` (``mesh`` given).
    Colours are RGBA in 0..1."""

    name: str
    kind: str
    size: tuple[float, ...]
    rgba: tuple[float, float, float, float]
    mesh: meshes.Mesh | None = None
    collide: bool = True

    def local_mesh(self) -> meshes.Mesh | None:
        if self.kind == "capsule":
            return meshes.capsule(self.size[0], self.size[1])
        if self.kind == "ellipsoid":
            return meshes.capsule(1.0, 0.0, segments=14, rings=4).scaled(np.array(self.size))
        if self.kind == "mesh":
            return self.mesh
        return None

    def sample_points(self) -> tuple[np.ndarray, np.ndarray]:
        """Surface points (K, 3) in the part's local frame and the edges (E, 2) joining
        them (mesh edges, or a box's 12 edges): used for hulls and waterline slicing.
        Read-only arrays, cached by shape (every episode reset rebuilds the same parts)."""
        if self.kind == "mesh":
            assert self.mesh is not None
            return self.mesh.vertices, _mesh_edges(self.mesh)
        return _shape_samples(self.kind, tuple(self.size))


def _mesh_edges(mesh: meshes.Mesh) -> np.ndarray:
    """The unique edges (E, 2) of a triangle mesh."""
    tri = mesh.indices.reshape(-1, 3)
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    return np.unique(edges, axis=0)


@functools.lru_cache(maxsize=1024)
def _shape_samples(kind: str, size: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    if kind == "box":
        corners = meshes.box_corners(np.array(size))
        diff = (np.abs(corners[:, None] - corners[None]) > 1e-12).sum(axis=2)
        points, edges = corners, np.argwhere(np.triu(diff == 1))
    else:
        mesh = Part("", kind, size, (0.0, 0.0, 0.0, 1.0)).local_mesh()
        assert mesh is not None
        points, edges = mesh.vertices, _mesh_edges(mesh)
    points.setflags(write=False)
    edges.setflags(write=False)
    return points, edges


@dataclass
class KinematicBody:
    """The PyBullet bodies of one actor's parts (and their mirrors).

    After :meth:`set_pose`, ``world_pos`` (P, 3) and ``world_rot`` (P, 3, 3) hold the parts'
    poses in the world frame. Given a camera frustum, ``set_pose`` parks the parts (and
    mirrors) that it cannot see at ``HIDDEN_Z`` instead, so that a render does not pay for
    them; without one, every part is placed (collision queries need them all).
    """

    client: int
    parts: list[Part]
    reflect: bool
    mirror_darkening: float = 0.55
    uids: list[int] = field(default_factory=list)
    mirror_uids: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        samples = [part.sample_points() for part in self.parts]
        self._point_part = np.concatenate(
            [np.full(len(pts), i) for i, (pts, _) in enumerate(samples)])
        self._points_local = np.concatenate([pts for pts, _ in samples])
        offsets = np.cumsum([0] + [len(pts) for pts, _ in samples[:-1]])
        self._edges = np.concatenate([e + o for (_, e), o in zip(samples, offsets, strict=True)])
        for part in self.parts:
            self.uids.append(self._create(part, mirrored=False))
            if self.reflect:
                self.mirror_uids.append(self._create(part, mirrored=True))
        self.world_pos = np.zeros((len(self.parts), 3))
        self.world_rot = np.tile(np.eye(3), (len(self.parts), 1, 1))
        # bounding radius (m) of each part about its origin, for frustum culling
        self.part_radius = np.array([float(np.linalg.norm(pts, axis=1).max()) for pts, _ in
                                     samples])
        # which bodies sit at HIDDEN_Z now (all do when created)
        self._parked = np.ones(len(self.uids), bool)
        self._mirror_parked = np.ones(len(self.mirror_uids), bool)
        # the parts with a collision shape (collision queries place and pair only these)
        self.solid_parts = np.array([i for i, part in enumerate(self.parts) if part.collide],
                                    int)

    def _create(self, part: Part, mirrored: bool) -> int:
        rgba = list(part.rgba)
        if mirrored:
            rgba = [c * self.mirror_darkening for c in rgba[:3]] + [1.0]
        kw = dict(physicsClientId=self.client)
        if part.kind == "box":
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=list(part.size), rgbaColor=rgba,
                                      **kw)
        else:
            mesh = part.local_mesh()
            assert mesh is not None
            if mirrored:
                mesh = mesh.mirrored()
            vis = p.createVisualShape(p.GEOM_MESH, fileName=meshes.ObjCache.path(mesh),
                                      rgbaColor=rgba, **kw)
        col = -1
        if part.collide and not mirrored:
            if part.kind == "box":
                col = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(part.size), **kw)
            elif part.kind == "capsule":
                col = p.createCollisionShape(p.GEOM_CAPSULE, radius=part.size[0],
                                             height=part.size[1], **kw)
            elif part.kind == "ellipsoid":  # the convex hull of the drawn mesh, not a ball
                col = p.createCollisionShape(p.GEOM_MESH,
                                             vertices=part.local_mesh().vertices.tolist(), **kw)
        return p.createMultiBody(0.0, col, vis, [0.0, 0.0, HIDDEN_Z], **kw)

    @property
    def all_uids(self) -> list[int]:
        return self.uids + self.mirror_uids

    def set_pose(self, root_pos: np.ndarray, root_rot: np.ndarray, local_pos: np.ndarray,
                 local_rot: np.ndarray, frustum: Frustum | None = None,
                 solid_only: bool = False) -> None:
        """Place the parts: root frame (3,), (3, 3) in the world; parts (P, 3), (P, 3, 3)
        in the root frame. With ``frustum``, parts and mirrors it cannot see are parked;
        ``solid_only`` places just the parts with a collision shape (a collision query's
        sync: mirrors and visual-only parts stay where they are)."""
        self.world_pos = root_pos + local_pos @ root_rot.T
        self.world_rot = root_rot @ local_rot
        if solid_only:
            solid = self.solid_parts
            quats = matrix_to_quaternion(self.world_rot[solid])
            reset, kw = p.resetBasePositionAndOrientation, dict(physicsClientId=self.client)
            for k, i in enumerate(solid.tolist()):
                reset(self.uids[i], self.world_pos[i].tolist(), quats[k].tolist(), **kw)
            self._parked[solid] = False
            return
        quats = matrix_to_quaternion(self.world_rot)
        if frustum is None:
            show = np.ones(len(self.uids), bool)
        else:
            show = frustum.spheres_visible(self.world_pos, self.part_radius)
        self._place(self.uids, self._parked, show, self.world_pos, quats)
        if self.reflect:
            mirrored_pos = self.world_pos * np.array([1.0, 1.0, -1.0])
            mirror_show = show if frustum is None else \
                frustum.spheres_visible(mirrored_pos, self.part_radius)
            self._place(self.mirror_uids, self._mirror_parked, mirror_show, mirrored_pos,
                        mirror_quaternion(quats))

    def _place(self, uids: list[int], parked: np.ndarray, show: np.ndarray, pos: np.ndarray,
               quats: np.ndarray) -> None:
        reset, kw = p.resetBasePositionAndOrientation, dict(physicsClientId=self.client)
        for i in np.nonzero(show)[0]:
            reset(uids[i], pos[i].tolist(), quats[i].tolist(), **kw)
        for i in np.nonzero(~show & ~parked)[0]:  # newly out of view
            reset(uids[i], [0.0, 0.0, HIDDEN_Z], [0.0, 0.0, 0.0, 1.0], **kw)
        parked[:] = ~show

    def surface_points(self) -> tuple[np.ndarray, np.ndarray]:
        """World surface samples (K, 3) of all parts and the part index of each (K,)."""
        pts = np.einsum("kij,kj->ki", self.world_rot[self._point_part], self._points_local)
        return pts + self.world_pos[self._point_part], self._point_part

    def above_water(self) -> tuple[np.ndarray, np.ndarray]:
        """The body's surface above z = 0: points (K, 3) above the water plus the
        waterline, where mesh edges cross the plane, and each point's part index."""
        pts, part = self.surface_points()
        above = pts[:, 2] >= 0.0
        a, b = self._edges[:, 0], self._edges[:, 1]
        cross = above[a] != above[b]
        pa, pb = pts[a[cross]], pts[b[cross]]
        t = (pa[:, 2] / (pa[:, 2] - pb[:, 2]))[:, None]
        waterline = pa + t * (pb - pa)
        waterline[:, 2] = 0.0
        return (np.concatenate([pts[above], waterline]),
                np.concatenate([part[above], part[a[cross]]]))
