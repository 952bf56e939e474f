"""A cheap stand-in for the renderer's visibility, computed without rendering.

The renderer's visibility (``gt.jsonl``) is seen pixels / silhouette pixels: occlusion by
other bodies and by the image border both lower it (seedlings too, where they hide a
body). The stand-in works on the projected boxes the sampler already has: the share of an
actor's box inside the image, times the share of that in-image part not covered by the
boxes of nearer actors (a nearer body in front along the camera ray hides what its box
covers). Seedlings are not modelled. Its error against the rendered visibility is
measured by ``paddysim pem visibility-check`` (:mod:`paddysim.pem.visibility_check`).
"""

from __future__ import annotations

GRID = 8  # points per side of the grid that estimates the covered share of a box


def stand_in(boxes: list, ranges: list[float], width: float, height: float) -> list[float]:
    """Per actor the visibility stand-in (0..1). ``boxes``: unclipped x1, y1, x2, y2 px per
    actor (None: behind the camera, visibility 0); ``ranges``: m from the camera (nearer
    actors hide farther ones); ``width``, ``height``: the image, px."""
    clipped = []
    for b in boxes:
        if b is None:
            clipped.append(None)
            continue
        x1, y1, x2, y2 = max(b[0], 0.0), max(b[1], 0.0), min(b[2], width), min(b[3], height)
        clipped.append((x1, y1, x2, y2) if x2 > x1 and y2 > y1 else None)
    out = []
    for i, (b, c) in enumerate(zip(boxes, clipped, strict=True)):
        if c is None:
            out.append(0.0)
            continue
        area = (b[2] - b[0]) * (b[3] - b[1])
        inside = (c[2] - c[0]) * (c[3] - c[1]) / area if area > 0 else 0.0
        front = [o for j, o in enumerate(clipped) if j != i and o is not None
                 and ranges[j] < ranges[i] and o[0] < c[2] and o[2] > c[0]
                 and o[1] < c[3] and o[3] > c[1]]
        if not front:
            out.append(inside)
            continue
        covered = 0
        for gy in range(GRID):
            y = c[1] + (gy + 0.5) * (c[3] - c[1]) / GRID
            for gx in range(GRID):
                x = c[0] + (gx + 0.5) * (c[2] - c[0]) / GRID
                covered += any(o[0] <= x < o[2] and o[1] <= y < o[3] for o in front)
        out.append(inside * (1.0 - covered / GRID ** 2))
    return out
