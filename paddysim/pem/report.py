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
    lines.extend(summary_v2(model))
    return "\n".join(lines)


def summary_v2(model: PerceptionErrorModel) -> list[str]:
    """The version 2 parts: edge biases by class and range, the miss chain, the cut body's
    box bottom, the geometry correction and the visibility stand-in's error (none for a
    version 1 model)."""
    if model.version < 2:
        return [f"  version {model.version}: one box noise for all ranges, independent "
                "misses (refit with `paddysim pem fit` for the version 2 parts)"]
    d = model.data
    bb = d["box_bias"]
    lines = [f"  version 2: edge biases (x1/w, y1/h, x2/w, y2/h vs the amodal box) from "
             f"{bb['all']['samples']} samples, lag-1 rho "
             + ", ".join(f"{v:.2f}" for v in bb["rho"])]
    for c in bb["cells"]:
        if c["samples"] >= bb["min_samples"]:
            lo, hi = bins.RANGE_EDGES[c["range_bin"]], bins.RANGE_EDGES[c["range_bin"] + 1]
            lines.append(f"    {c['class']:<13} {lo:g}-{hi:g} m ({c['samples']}): mean "
                         + " ".join(f"{v:+.3f}" for v in c["mean"]) + "; std "
                         + " ".join(f"{v:.3f}" for v in c["std"]))
    mc = d["miss_chain"]
    hm = [m / n if n else None for m, n in zip(mc["miss_after_hit"], mc["after_hit"],
                                               strict=True)]
    mh = [h / n if n else None for h, n in zip(mc["hit_after_miss"], mc["after_miss"],
                                               strict=True)]
    lines.append(f"  miss chain: pooled persistence {model.miss_lam_pooled:.2f} (lag-1 "
                 f"correlation of hits; 0 = independent misses); P(miss | hit) "
                 f"{sum(mc['miss_after_hit'])}/{sum(mc['after_hit'])}, P(hit | miss) "
                 f"{sum(mc['hit_after_miss'])}/{sum(mc['after_miss'])}; by range bin "
                 + ", ".join(f"{bins.RANGE_EDGES[i]:g} m: {a:.2f}/{b:.2f}"
                             for i, (a, b) in enumerate(zip(hm, mh, strict=True))
                             if a is not None and b is not None))
    border = d.get("box_border")
    if border is not None and border["all"]["quantiles"] is not None:
        q = dict(zip(border["levels"], border["all"]["quantiles"], strict=True))
        lines.append(f"  box border: the box bottom of a body cut by the image's bottom edge "
                     f"from {border['all']['samples']} tracked frames, share of the image "
                     f"height p10 {q[0.1]:.2f}, median {q[0.5]:.2f}, p90 {q[0.9]:.2f} (all "
                     f"classes and ranges; {len(border['cells'])} cells)")
    if d.get("geometry") is not None:
        n = sum(c["samples"] for c in d["geometry"]["cells"])
        lines.append(f"  geometry: projected cylinder → amodal box offsets from {n} rendered "
                     "samples (`pem visibility-check`), applied before the edge biases")
    vs = d.get("visibility_stand_in")
    if vs and vs.get("stand_in"):
        a, b = vs["stand_in"], vs["in_image"]
        lines.append(f"  visibility stand-in vs rendered ({vs['samples']} samples): bias "
                     f"{a['bias']:+.3f}, MAE {a['mae']:.3f}, corr {a['corr']}; the in-image "
                     f"share alone: bias {b['bias']:+.3f}, MAE {b['mae']:.3f}, corr {b['corr']}")
    return lines


def plot(model: PerceptionErrorModel, out: Path) -> Path:
    """Write ``out`` (PNG): detection and tracked share by range, detection by visibility,
    confirmation delay histogram."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    centres = bins.centres(bins.RANGE_EDGES)
    v2 = model.version >= 2
    fig, grid = plt.subplots(2 if v2 else 1, 3, figsize=(13, 7.6 if v2 else 3.8),
                             squeeze=False)
    axes = grid[0]
    if v2:
        _plot_v2(model, grid[1], centres)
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


def _plot_v2(model: PerceptionErrorModel, axes, centres: list[float]) -> None:
    """Version 2 panels: the bottom and top edge biases by range per class (with their
    spread), the miss chain's transition rates by range, the geometry correction."""
    bb = model.data["box_bias"]
    ax = axes[0]
    for cls in CLASSES:
        cells = [c for c in bb["cells"] if c["class"] == cls and c["samples"] >= bb["min_samples"]]
        if not cells:
            continue
        xs = [centres[c["range_bin"]] for c in cells]
        for j, style in ((3, "o-"), (1, "s--")):
            ax.errorbar(xs, [c["mean"][j] for c in cells], yerr=[c["std"][j] for c in cells],
                        fmt=style, capsize=2, label=f"{cls} {'bottom' if j == 3 else 'top'}")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xscale("symlog", linthresh=2.0)
    ax.set_xlabel("range from the camera (m)")
    ax.set_ylabel("edge bias vs amodal box (share of its height)")
    ax.legend(fontsize=7)
    ax = axes[1]
    mc = model.data["miss_chain"]
    for num, den, label in (("miss_after_hit", "after_hit", "P(miss | hit)"),
                            ("hit_after_miss", "after_miss", "P(hit | miss)")):
        pts = [(centres[i], k / n) for i, (k, n) in enumerate(zip(mc[num], mc[den],
                                                                  strict=True)) if n]
        if pts:
            ax.plot(*zip(*pts, strict=True), "o-", label=label)
    ax.plot(centres, model.miss_lam, "k:", label="persistence used")
    ax.set_xscale("symlog", linthresh=2.0)
    ax.set_xlabel("range from the camera (m)")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=7)
    ax = axes[2]
    geo = model.data.get("geometry")
    if geo:
        for cls in CLASSES:
            cells = [c for c in geo["cells"] if c["class"] == cls]
            if cells:
                ax.plot([centres[c["range_bin"]] for c in cells], [c["mean"][3] for c in cells],
                        "o-", label=f"{cls}: cylinder bottom − amodal (share of h)")
        ax.set_xscale("symlog", linthresh=2.0)
        ax.set_xlabel("range from the camera (m)")
        ax.legend(fontsize=7)
    else:
        ax.set_axis_off()
