"""Per-epoch training log: a CSV of total / per-scale / per-term losses and a loss-curve PNG.

The PNG mirrors the paper's Fig. 6: (a) training and validation loss, (b) the same per
scale (``output_0_loss`` is the 13×13 scale, ``output_1_loss`` the 26×26 one, ...). Both
files are written to a temporary name and renamed, so a kill never leaves half a file.
"""

from __future__ import annotations

import csv
from pathlib import Path

from perception.fileio import atomic_path


def columns(num_scales: int) -> list[str]:
    """CSV header for a model with ``num_scales`` output grids."""
    cols = ["epoch", "lr", "train_loss", "val_loss"]
    for s in range(num_scales):
        cols += [f"train_output_{s}_loss", f"val_output_{s}_loss"]
    for split in ("train", "val"):
        cols += [f"{split}_conf", f"{split}_class", f"{split}_bbox"]
    return cols + ["seconds"]


def _replace_into(path: Path, write) -> None:
    with atomic_path(path) as tmp:
        write(str(tmp))


def write_csv(path: Path, rows: list[dict], num_scales: int) -> None:
    """Write all epochs' rows (dicts keyed by :func:`columns`)."""
    cols = columns(num_scales)

    def write(tmp: str) -> None:
        with open(tmp, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
            writer.writeheader()
            for row in rows:
                writer.writerow({k: (f"{row[k]:.6g}" if isinstance(row.get(k), float) else row.get(k, ""))
                                 for k in cols})

    _replace_into(path, write)


def plot_losses(path: Path, rows: list[dict], num_scales: int, title: str) -> None:
    """Two-panel loss-curve PNG: totals, then per scale (train solid, validation dashed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    epochs = [r["epoch"] for r in rows]
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(10, 4))
    ax_a.plot(epochs, [r["train_loss"] for r in rows], "o-", label="loss")
    ax_a.plot(epochs, [r["val_loss"] for r in rows], "o--", label="val_loss")
    ax_a.set_title(f"(a) {title}")
    for s in range(num_scales):
        line = ax_b.plot(epochs, [r[f"train_output_{s}_loss"] for r in rows], "o-",
                         label=f"output_{s}_loss")[0]
        ax_b.plot(epochs, [r[f"val_output_{s}_loss"] for r in rows], "o--", color=line.get_color(),
                  label=f"val_output_{s}_loss")
    ax_b.set_title("(b) per scale")
    for ax in (ax_a, ax_b):
        ax.set_xlabel("epoch")
        ax.set_ylabel("loss")
        ax.legend()
        ax.grid(alpha=0.3)
    fig.tight_layout()
    _replace_into(path, lambda tmp: fig.savefig(tmp, dpi=100, format="png"))
    plt.close(fig)
