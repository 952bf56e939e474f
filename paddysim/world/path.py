"""The transplanter's path: a boustrophedon over the field, and a pure-pursuit follower.

Field frame: x east, y north (m). The path runs straight rows along +x / -x, ``spacing`` m
apart (one pass of a 4-row transplanter = 4 x 0.30 m = 1.2 m), joined by semicircular
headland turns. The path is a dense polyline with cumulative arc length, so projection
and look-ahead are vectorised searches.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Path:
    """A polyline (N, 2) in metres with arc length s (N,) and per-point straight flag."""

    points: np.ndarray
    s: np.ndarray
    straight: np.ndarray
    pass_start: np.ndarray  # (passes,) arc length where each straight pass begins

    @classmethod
    def from_points(cls, points: np.ndarray, straight: np.ndarray,
                    pass_start_index: list[int]) -> Path:
        seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        return cls(points, s, straight, s[np.asarray(pass_start_index, int)])

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def point_at(self, s: float) -> np.ndarray:
        """Position (2,) at arc length ``s`` (clamped to the path)."""
        s = min(max(float(s), 0.0), self.length)
        # interpolate within the bracketing segment only: the same numbers as over the
        # whole polyline, without scanning it (this runs every world step)
        i = int(np.searchsorted(self.s, s, side="right"))
        lo, hi = max(i - 1, 0), min(i + 1, len(self.s))
        xs, pts = self.s[lo:hi], self.points[lo:hi]
        return np.array([np.interp(s, xs, pts[:, 0]), np.interp(s, xs, pts[:, 1])])

    def heading_at(self, s: float) -> float:
        """Tangent direction (rad) at arc length ``s``."""
        i = int(np.clip(np.searchsorted(self.s, s) - 1, 0, len(self.s) - 2))
        d = self.points[i + 1] - self.points[i]
        return float(np.arctan2(d[1], d[0]))

    def project(self, xy: np.ndarray, s_hint: float, window: float = 3.0) -> tuple[float, float]:
        """Arc length of the closest point near ``s_hint`` and the signed cross-track
        error (m, + = left of the path)."""
        lo = np.searchsorted(self.s, s_hint - window)
        hi = min(np.searchsorted(self.s, s_hint + window) + 1, len(self.s) - 1)
        a, b = self.points[max(lo - 1, 0):hi], self.points[max(lo - 1, 0) + 1:hi + 1]
        d = b - a
        seg_len2 = np.maximum((d ** 2).sum(axis=1), 1e-12)
        t = np.clip(((xy - a) * d).sum(axis=1) / seg_len2, 0.0, 1.0)
        closest = a + d * t[:, None]
        dist2 = ((xy - closest) ** 2).sum(axis=1)
        j = int(np.argmin(dist2))
        s = float(self.s[max(lo - 1, 0) + j] + t[j] * np.sqrt(seg_len2[j]))
        cross = d[j, 0] * (xy[1] - a[j, 1]) - d[j, 1] * (xy[0] - a[j, 0])
        return s, float(np.sign(cross) * np.sqrt(dist2[j]))


def boustrophedon(origin: np.ndarray, row_length: float, spacing: float, passes: int,
                  step: float = 0.05) -> Path:
    """Rows along +x starting at ``origin`` (2,), each next pass ``spacing`` m to the left
    (+y), joined by semicircle headland turns of radius spacing/2."""
    pts, straight, starts, count = [], [], [], 0
    for i in range(passes):
        starts.append(count)
        y = origin[1] + i * spacing
        xs = np.arange(0.0, row_length + 1e-9, step)
        row = np.stack([xs, np.full_like(xs, y)], axis=1) if i % 2 == 0 else \
            np.stack([row_length - xs, np.full_like(xs, y)], axis=1)
        row[:, 0] += origin[0]
        pts.append(row)
        straight.append(np.ones(len(row), bool))
        count += len(row)
        if i < passes - 1:
            r = spacing / 2.0
            n = max(int(np.pi * r / step), 4)
            ang = np.linspace(-np.pi / 2, np.pi / 2, n)[1:-1]
            if i % 2 == 0:  # turning left at the east end
                cx = origin[0] + row_length
                arc = np.stack([cx + r * np.cos(ang), y + r + r * np.sin(ang)], axis=1)
            else:  # turning right at the west end
                cx = origin[0]
                arc = np.stack([cx - r * np.cos(ang), y + r + r * np.sin(ang)], axis=1)
            pts.append(arc)
            straight.append(np.zeros(len(arc), bool))
            count += len(arc)
    return Path.from_points(np.concatenate(pts), np.concatenate(straight), starts)


@dataclass
class PurePursuit:
    """Pure pursuit: steer the rear axle towards the path point ``lookahead`` m ahead.

    Curvature = 2 sin(alpha) / L_d; steering angle = atan(wheelbase * curvature).
    """

    path: Path
    wheelbase: float
    lookahead: float = 1.6
    max_steer: float = 0.6
    s: float = 0.0

    def steer(self, xy: np.ndarray, heading: float, lateral_offset: float = 0.0) -> float:
        """Steering angle (rad, + = left) from the estimated pose; tracks a path shifted
        ``lateral_offset`` m to the left (for avoidance)."""
        self.s, _ = self.path.project(xy, self.s)
        s_goal = self.s + self.lookahead
        goal = self.path.point_at(s_goal)
        if lateral_offset:
            h = self.path.heading_at(s_goal)
            goal = goal + lateral_offset * np.array([-np.sin(h), np.cos(h)])
        d = goal - xy
        alpha = np.arctan2(d[1], d[0]) - heading
        curvature = 2.0 * np.sin(alpha) / max(np.hypot(*d), 1e-6)
        return float(np.clip(np.arctan(self.wheelbase * curvature), -self.max_steer,
                             self.max_steer))
