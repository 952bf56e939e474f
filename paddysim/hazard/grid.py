"""The detection-area grid ahead of the machine and its coarse zones.

Coordinates: ``x`` metres ahead of the machine's front (the camera crossbar,
:data:`paddysim.envs.geometry.FRONT` ahead of the rear axle), ``y`` metres to its left
(negative: right), the machine on the line ``y = 0`` heading +x. A cell is a square of
``cell`` metres; cells are indexed ``(i, j)``: ``i`` along ``x`` from the near edge, ``j``
along ``y`` from the right-most edge.

Zones, in the spirit of REDA's coarse zones: the **stopping zone** is the lane (``|y| <=
lane_half_width``) from the front to the stopping distance ``S``; the **lane** is the same
strip over the whole grid. A cell belongs to a zone when it overlaps it by a positive area.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.errors import InputError


@dataclass(frozen=True)
class Grid:
    """Cells over ``[ahead[0], ahead[1]] x [lateral[0], lateral[1]]`` m, ``cell`` m wide."""

    ahead: tuple[float, float] = (0.0, 30.0)
    lateral: tuple[float, float] = (-8.0, 8.0)
    cell: float = 1.0

    def __post_init__(self) -> None:
        (a0, a1), (l0, l1), c = self.ahead, self.lateral, self.cell
        if not all(map(math.isfinite, (a0, a1, l0, l1, c))):
            raise InputError("detection area: --ahead, --lateral and --cell must be finite.")
        if c <= 0:
            raise InputError(f"--cell {c:g}: must be above 0 m.")
        if a0 < 0 or a1 <= a0:
            raise InputError(f"--ahead {a0:g}:{a1:g}: give NEAR:FAR with 0 <= NEAR < FAR "
                             "(metres ahead of the machine's front).")
        if l1 <= l0:
            raise InputError(f"--lateral {l0:g}:{l1:g}: give RIGHT:LEFT with RIGHT < LEFT "
                             "(metres, left positive).")
        for name, (lo, hi) in (("--ahead", self.ahead), ("--lateral", self.lateral)):
            n = (hi - lo) / c
            if abs(n - round(n)) > 1e-6:
                raise InputError(f"{name} {lo:g}:{hi:g}: its span is not a whole number of "
                                 f"--cell {c:g} m cells.")

    @property
    def shape(self) -> tuple[int, int]:
        """(rows along x, columns along y)."""
        return (round((self.ahead[1] - self.ahead[0]) / self.cell),
                round((self.lateral[1] - self.lateral[0]) / self.cell))

    @property
    def size(self) -> int:
        rows, cols = self.shape
        return rows * cols

    def x_edges(self) -> np.ndarray:
        return self.ahead[0] + self.cell * np.arange(self.shape[0] + 1)

    def y_edges(self) -> np.ndarray:
        return self.lateral[0] + self.cell * np.arange(self.shape[1] + 1)

    def centre(self, i: int, j: int) -> tuple[float, float]:
        """The centre (x, y) m of cell ``(i, j)``."""
        return (self.ahead[0] + (i + 0.5) * self.cell, self.lateral[0] + (j + 0.5) * self.cell)

    def cells(self) -> list[tuple[int, int]]:
        """Every ``(i, j)``, near rows first, right to left within a row."""
        rows, cols = self.shape
        return [(i, j) for i in range(rows) for j in range(cols)]

    def in_lane(self, j: int, half_width: float) -> bool:
        """Whether column ``j`` overlaps the lane ``|y| <= half_width`` by a positive width."""
        y0 = self.lateral[0] + j * self.cell
        return y0 < half_width - 1e-9 and y0 + self.cell > -half_width + 1e-9

    def in_stop_zone(self, i: int, j: int, zone: StopZone) -> bool:
        """Whether cell ``(i, j)`` overlaps ``zone`` by a positive area."""
        x0 = self.ahead[0] + i * self.cell
        return self.in_lane(j, zone.half_width) and x0 < zone.length - 1e-9 and \
            x0 + self.cell > 1e-9

    def to_json(self) -> dict:
        rows, cols = self.shape
        return {"ahead_m": list(self.ahead), "lateral_m": list(self.lateral),
                "cell_m": self.cell, "rows": rows, "columns": cols,
                "frame": "x ahead of the machine's front, y left of its centre line (m)"}


def stopping_distance(speed: float, reaction_s: float, decel: float) -> float:
    """Metres the machine covers from a hazard's appearance to standstill: ``v t_r +
    v² / (2 a)`` (speed m/s, reaction s, deceleration m/s²)."""
    if speed < 0 or reaction_s < 0 or decel <= 0:
        raise InputError("stopping distance: speed and reaction must be >= 0 and the "
                         "deceleration above 0.")
    return speed * reaction_s + speed * speed / (2.0 * decel)


@dataclass(frozen=True)
class StopZone:
    """The lane ``|y| <= half_width`` m from the front to ``length`` m ahead, and how its
    length was chosen (``source``: the flag, or the speed / reaction / deceleration)."""

    length: float
    half_width: float = 1.5
    source: dict | None = None

    def to_json(self) -> dict:
        return {"length_m": round(self.length, 4), "half_width_m": self.half_width,
                **(self.source or {})}


def band(ok: list[bool]) -> tuple[int, int] | None:
    """The first run of consecutive True values as ``(first, last)`` indices, or None."""
    start = next((k for k, v in enumerate(ok) if v), None)
    if start is None:
        return None
    end = start
    while end + 1 < len(ok) and ok[end + 1]:
        end += 1
    return start, end


def zone_scores(grid: Grid, zone: StopZone, detected: np.ndarray, confirmed: np.ndarray,
                trials: np.ndarray, lower: np.ndarray, cover: float = 0.99,
                confirm: float = 0.95) -> dict:
    """One target's zone scores from per-cell arrays of ``grid.shape``: counts of trials
    ``trials``, ``detected``, ``confirmed`` and the Wilson lower bounds ``lower``.

    - ``stop_zone_coverage``: the share of the stopping zone's cells whose lower bound of
      the detection probability reaches ``cover``;
    - ``confirmed_95``: the first band of consecutive rows (near to far) in which every lane
      cell has a confirmed track in at least ``confirm`` of its trials, as ``from_m`` (near
      edge) and ``to_m`` (far edge: the range), or None where no row reaches it;
    - ``lane_detection_p``: detected / trials pooled over the lane's cells.
    """
    rows, cols = grid.shape
    zone_cells = [(i, j) for i in range(rows) for j in range(cols)
                  if grid.in_stop_zone(i, j, zone)]
    covered = sum(1 for i, j in zone_cells if lower[i, j] >= cover - 1e-12)
    lane = [j for j in range(cols) if grid.in_lane(j, zone.half_width)]
    ok = []
    for i in range(rows):
        n = trials[i, lane]
        ok.append(bool(len(lane)) and bool(np.all(n > 0)) and
                  bool(np.all(confirmed[i, lane] >= confirm * n - 1e-9)))
    run = band(ok)
    x = grid.x_edges()
    n_lane, d_lane = int(trials[:, lane].sum()), int(detected[:, lane].sum())
    return {
        "stop_zone_cells": len(zone_cells),
        "stop_zone_covered": covered,
        "stop_zone_coverage": round(covered / len(zone_cells), 4) if zone_cells else None,
        "confirmed_95": None if run is None else
        {"from_m": round(float(x[run[0]]), 4), "to_m": round(float(x[run[1] + 1]), 4)},
        "lane_detection_p": round(d_lane / n_lane, 4) if n_lane else None,
    }
