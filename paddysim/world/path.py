"""The transplanter's path: a boustrophedon over the field, and a pure-pursuit follower.

Field frame: x east, y north (m). The path runs straight rows along +x / -x, ``spacing`` m
apart (one pass of a 4-row transplanter = 4 x 0.30 m = 1.2 m), joined by semicircular
headland turns. The path is a dense polyline with cumulative arc length, so projection
and look-ahead are vectorised searches.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np


@dataclass
class Path:
    """A polyline (N, 2) in metres with arc length s (N,) and per-point straight flag.

    The queries below run several times per world step, so they work on Python float
    lists (``bisect`` and ``math``) rather than on small numpy arrays, whose per-call
    overhead would dominate.
    """

    points: np.ndarray
    s: np.ndarray
    straight: np.ndarray
    pass_start: np.ndarray  # (passes,) arc length where each straight pass begins

    def __post_init__(self) -> None:
        self._s = self.s.tolist()
        self._x = self.points[:, 0].tolist()
        self._y = self.points[:, 1].tolist()

    @classmethod
    def from_points(cls, points: np.ndarray, straight: np.ndarray,
                    pass_start_index: list[int]) -> Path:
        seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        return cls(points, s, straight, s[np.asarray(pass_start_index, int)])

    @property
    def arc_lengths(self) -> list[float]:
        """``s`` as a Python list (for ``bisect``)."""
        return self._s

    @property
    def length(self) -> float:
        return self._s[-1]

    def point_at(self, s: float) -> np.ndarray:
        """Position (2,) at arc length ``s`` (clamped to the path)."""
        arc = self._s
        s = min(max(float(s), 0.0), arc[-1])
        i = bisect.bisect_right(arc, s)  # arc[i - 1] <= s < arc[i]
        if i >= len(arc):
            return np.array([self._x[-1], self._y[-1]])
        j = max(i - 1, 0)
        t = (s - arc[j]) / (arc[i] - arc[j]) if arc[i] > arc[j] else 0.0
        x, y = self._x, self._y
        return np.array([x[j] + t * (x[i] - x[j]), y[j] + t * (y[i] - y[j])])

    def heading_at(self, s: float) -> float:
        """Tangent direction (rad) at arc length ``s``."""
        i = min(max(bisect.bisect_left(self._s, s) - 1, 0), len(self._s) - 2)
        return math.atan2(self._y[i + 1] - self._y[i], self._x[i + 1] - self._x[i])

    def _segment(self, j: int, px: float, py: float) -> tuple[float, float]:
        """Squared distance from (px, py) to segment j and the foot's fraction t in 0..1."""
        x, y = self._x, self._y
        ax, ay = x[j], y[j]
        dx, dy = x[j + 1] - ax, y[j + 1] - ay
        len2 = max(dx * dx + dy * dy, 1e-12)
        t = min(max(((px - ax) * dx + (py - ay) * dy) / len2, 0.0), 1.0)
        ex, ey = px - (ax + dx * t), py - (ay + dy * t)
        return ex * ex + ey * ey, t

    def _result(self, j: int, t: float, d2: float, px: float, py: float) -> tuple[float, float]:
        x, y = self._x, self._y
        dx, dy = x[j + 1] - x[j], y[j + 1] - y[j]
        s = self._s[j] + t * math.sqrt(max(dx * dx + dy * dy, 1e-12))
        cross = dx * (py - y[j]) - dy * (px - x[j])
        return s, math.copysign(math.sqrt(d2), cross) if cross != 0.0 else 0.0

    def project(self, xy: np.ndarray, s_hint: float, window: float = 3.0) -> tuple[float, float]:
        """Arc length of the closest point near ``s_hint`` (within ``window`` m of arc
        length) and the signed cross-track error (m, + = left of the path).

        A descent from the segment at ``s_hint`` finds the nearest segment when the point
        is close to the path (the distance along the polyline is then unimodal: other rows
        are 1.2 m away); farther off (an avoidance manoeuvre) the whole window is searched.
        """
        px, py = float(xy[0]), float(xy[1])
        last = len(self._s) - 2
        j = min(max(bisect.bisect_right(self._s, s_hint) - 1, 0), last)
        d2, t = self._segment(j, px, py)
        start = j
        for step in (1, -1):
            if step == -1 and j != start:
                break  # the descent went forward: the segment behind is the farther one
            while 0 <= j + step <= last:
                d2n, tn = self._segment(j + step, px, py)
                if d2n >= d2:
                    break
                j, d2, t = j + step, d2n, tn
        if d2 < _DESCENT_TRUSTED_M ** 2 and abs(self._s[j] - s_hint) <= window:
            return self._result(j, t, d2, px, py)
        return self._project_window(px, py, s_hint, window)

    def _project_window(self, px: float, py: float, s_hint: float,
                        window: float) -> tuple[float, float]:
        """Exhaustive search of the segments within ``window`` m of ``s_hint``."""
        lo = max(bisect.bisect_left(self._s, s_hint - window) - 1, 0)
        hi = min(bisect.bisect_left(self._s, s_hint + window) + 1, len(self._s) - 1)
        best = (math.inf, 0.0, lo)
        for j in range(lo, hi):
            d2, t = self._segment(j, px, py)
            if d2 < best[0]:
                best = (d2, t, j)
        d2, t, j = best
        return self._result(j, t, d2, px, py)


#: Below this distance (m) to the path, the descent in :meth:`Path.project` is trusted.
_DESCENT_TRUSTED_M = 0.3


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
        gx, gy = self.path.point_at(s_goal).tolist()
        if lateral_offset:
            h = self.path.heading_at(s_goal)
            gx, gy = gx - lateral_offset * math.sin(h), gy + lateral_offset * math.cos(h)
        dx, dy = gx - float(xy[0]), gy - float(xy[1])
        alpha = math.atan2(dy, dx) - heading
        curvature = 2.0 * math.sin(alpha) / max(math.hypot(dx, dy), 1e-6)
        steer = math.atan(self.wheelbase * curvature)
        return min(max(steer, -self.max_steer), self.max_steer)
