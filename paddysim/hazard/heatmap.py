"""Heat maps of a detection-area map: for one target, the detection probability and its
Wilson lower bound over the grid, the machine drawn at the bottom and the stopping zone
outlined. Matplotlib's Agg backend with no creation metadata: the same numbers give the
same PNG bytes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from paddysim.envs.geometry import FRONT, HALF_WIDTH, REAR
from paddysim.hazard.grid import Grid, StopZone


def write_heatmap(path: Path, grid: Grid, zone: StopZone, title: str, p: np.ndarray,
                  lower: np.ndarray) -> Path:
    """Two panels (``p`` and ``lower``, arrays of ``grid.shape``; NaN cells blank) into
    ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    (a0, a1), (l0, l1) = grid.ahead, grid.lateral
    fig, axes = plt.subplots(1, 2, figsize=(10, 6), dpi=100, sharey=True)
    for ax, data, name in ((axes[0], p, "detection probability"),
                           (axes[1], lower, "Wilson lower bound (95 %)")):
        im = ax.imshow(np.ma.masked_invalid(data), origin="lower", extent=(l0, l1, a0, a1),
                       vmin=0.0, vmax=1.0, cmap="viridis", interpolation="nearest",
                       aspect="equal")
        ax.invert_xaxis()  # left of the machine on the left, as the camera sees it
        machine = FRONT - REAR
        ax.add_patch(Rectangle((-HALF_WIDTH, -machine), 2 * HALF_WIDTH, machine,
                               facecolor="0.35", edgecolor="black"))
        ax.add_patch(Rectangle((-zone.half_width, 0.0), 2 * zone.half_width, zone.length,
                               fill=False, edgecolor="red", linestyle="--", linewidth=1.2))
        ax.set_ylim(-machine - 0.3, a1)
        edge = max(HALF_WIDTH, zone.half_width) + 0.3
        ax.set_xlim(max(l1, edge), min(l0, -edge))
        ax.set_xlabel("lateral (m, + left)")
        ax.set_title(name, fontsize=10)
    axes[0].set_ylabel("ahead of the machine's front (m)")
    fig.colorbar(im, ax=axes, shrink=0.8)
    fig.suptitle(f"{title}; red: stopping zone ({zone.length:.2f} m)", fontsize=11)
    fig.savefig(path, format="png", metadata={"Software": None})
    plt.close(fig)
    return path
