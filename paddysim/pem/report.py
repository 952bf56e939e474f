"""``paddysim pem report``: the model's curves as a PNG and a short text summary."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from paddysim.pem import bins
from paddysim.pem.model import PerceptionErrorModel

CLASSES = ("person", "water_buffalo")


def detection_by_range(model: PerceptionErrorModel, class_name: str | None = None
                       ) -> list[float | None]:
    """Pooled hit share per range bin (over postures and visibility; one class or all)."""
    n_bins = len(bins.RANGE_EDGES) - 1
    hits, trials = np.zeros(n_bins), np.zeros(n_bins)
    for c in model.data["detection"]["cells"]:
        if class_name is None or c["class"] == class_name:
            hits[c["range_bin"]] += c["hits"]
            trials[c["range_bin"]] += c["trials"]
    return [float(h / n) if n else None for h, n in zip(hits, trials, strict=True)]


def detection_by(model: PerceptionErrorModel, key: str) -> dict:
    """Pooled hit share by ``key`` ("visibility_bin" or "posture")."""
    out: dict = {}
    for c in model.data["detection"]["cells"]:
        k = c[key]
        h, n = out.get(k, (0, 0))
        out[k] = (h + c["hits"], n + c["trials"])
    return {k: h / n for k, (h, n) in sorted(out.items()) if n}


def summary(model: PerceptionErrorModel) -> str:
    d = model.data
    tr, ft, bz = d["tracking"], d["false_tracks"], d["blind_zone"]
    src = d["fitted_from"]
    lines = [
        f"{model.source}: fitted from {len(src['runs'])} runs, {src['frames']} frames, "
        f"{src['actor_frames']} object-frames",
        f"  blind zone: tracked in under half the frames within {bz['range_m']} m of the "
        f"camera ({bz['ahead_of_front_m']} m ahead of the machine's front), and wherever the "
        "camera cannot see",
        f"  detection overall {model.overall:.3f}; by posture: " + ", ".join(
            f"{k} {v:.2f}" for k, v in detection_by(model, "posture").items()),
        "  box noise (mean, std, lag-1 rho) of centre x/w, bottom/h, log w, log h: " + "; ".join(
            f"{m:+.3f} {s:.3f} {r:.2f}" for m, s, r in zip(model.noise_mean, model.noise_std,
                                                           model.noise_rho, strict=True)),
        f"  confirmation delay (frames): {dict(zip(tr['confirmation_delay_frames']['values'], tr['confirmation_delay_frames']['counts'], strict=True))}",  # noqa: E501
        f"  per frame: track loss {tr['loss_per_frame']:.4f}, ID switch "
        f"{tr['id_switch_per_frame']:.4f}; coasting one missed frame {tr['coast_prob']:.2f}",
        f"  false tracks: {ft['per_minute']:.2f} per minute ({ft['count']} seen)",
    ]
    return "\n".join(lines)


def plot(model: PerceptionErrorModel, out: Path) -> Path:
    """Write ``out`` (PNG): detection and tracked share by range, detection by visibility,
    confirmation delay histogram."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    centres = bins.centres(bins.RANGE_EDGES)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    ax = axes[0]
    for cls in CLASSES:
        p = detection_by_range(model, cls)
        xs = [x for x, v in zip(centres, p, strict=True) if v is not None]
        ax.plot(xs, [v for v in p if v is not None], "o-", label=f"detected: {cls}")
    p = model.p_tracked_by_range()
    ax.plot([x for x, v in zip(centres, p, strict=False) if v is not None],
            [v for v in p if v is not None], "k^--", label="tracked (all)")
    ax.axvspan(0, max(model.blind_zone_m, 1e-3), color="red", alpha=0.15, label="blind zone")
    ax.set_xscale("symlog", linthresh=2.0)
    ax.set_xlabel("range from the camera (m)")
    ax.set_ylabel("share of frames")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=7)
    ax = axes[1]
    vis = detection_by(model, "visibility_bin")
    ax.bar([bins.centres(bins.VISIBILITY_EDGES)[k] for k in vis], list(vis.values()),
           width=0.2)
    ax.set_xlabel("visibility")
    ax.set_ylabel("detected share")
    ax.set_ylim(0, 1.05)
    ax = axes[2]
    tr = model.data["tracking"]["confirmation_delay_frames"]
    ax.bar(tr["values"], tr["counts"])
    ax.set_xlabel("confirmation delay (frames)")
    ax.set_ylabel("objects")
    fig.suptitle(f"perception error model: {Path(model.source).name}")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
