"""The bins the detection table is kept in: ground range from the camera and visibility."""

from __future__ import annotations

import bisect

# m: horizontal distance from the camera to the object's ground point; fine near the
# machine, where the blind zone is
RANGE_EDGES = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 13.0, 16.0, 20.0,
               25.0, 40.0)
# share of the object's silhouette that is seen (occlusion and the image border)
VISIBILITY_EDGES = (0.0, 0.25, 0.5, 0.75, 1.0)


def range_bin(r: float) -> int:
    """Index of the range bin holding ``r`` m (the last bin takes everything beyond)."""
    return min(max(bisect.bisect_right(RANGE_EDGES, r) - 1, 0), len(RANGE_EDGES) - 2)


def visibility_bin(v: float) -> int:
    """Index of the visibility bin holding ``v`` (0..1; 1 falls in the last bin)."""
    return min(max(bisect.bisect_right(VISIBILITY_EDGES, v) - 1, 0), len(VISIBILITY_EDGES) - 2)


def centres(edges: tuple[float, ...]) -> list[float]:
    return [0.5 * (a + b) for a, b in zip(edges[:-1], edges[1:], strict=True)]
