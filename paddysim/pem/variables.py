"""``paddysim pem validate --per-variable RUN_DIR…``: the model against real tracks, one
fitted quantity at a time, on held-out run folders.

For each held-out run the real side is what the stack did (:mod:`paddysim.pem.states`);
the pem side replays the same ground truth (each actor's class, posture, range and the
rendered visibility, frame by frame) through the model: detection (with the miss chain),
the tracker emulation and the box-edge errors, as the env's sampler draws them. From both
sides the same quantities are read per object:

- ``detected``, ``tracked``: 0/1 per object-frame in view;
- ``edge_x1`` … ``edge_y2``: each edge's error against the amodal box (units of its width
  or height), per tracked object-frame at least half seen and inside the image;
- ``bottom_cut``: the tracked box's bottom as a share of the image height, per tracked
  object-frame whose amodal box ends below the image (a body cut by the bottom edge);
- ``confirmation_delay``: frames from an untracked object's first detection to its track;
- ``track_length``: frames of one track id on one object without a break;
- ``miss_run``: frames of a run of misses between two hits (correlated misses).

Per quantity and range bin (``RANGE_EDGES``, m from the camera, at the sample's frame or
the start of a run): the Kolmogorov–Smirnov and Wasserstein distances between the pem
and the real samples, and the noise floor KS(real, real) between two halves of the real
objects. A bin *passes* when KS(pem, real) <= floor + ``MARGIN``; it is judged only with
``MIN_SAMPLES`` or more samples on each side.
"""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from paddysim.pem import bins
from paddysim.pem.distances import halves, ks, wasserstein
from paddysim.pem.edges import edge_errors
from paddysim.pem.model import PerceptionErrorModel
from paddysim.pem.runs import Run, load_run
from paddysim.pem.sampler import TrackerEmulation, _State, box_bottom, detect_draw, edge_offsets
from paddysim.pem.states import FrameState, box_reference, object_states, stretches
from perception.tables import markdown_table

QUANTITIES = ("detected", "tracked", "edge_x1", "edge_y1", "edge_x2", "edge_y2",
              "bottom_cut", "confirmation_delay", "track_length", "miss_run")
RANGE_EDGES = (0.0, 2.0, 4.0, 8.0, 16.0, 40.0)  # m: coarser than the fit's, for counts
MIN_SAMPLES, MARGIN = 400, 0.05


def _rbin(r: float) -> int:
    for i in range(len(RANGE_EDGES) - 1):
        if r < RANGE_EDGES[i + 1]:
            return i
    return len(RANGE_EDGES) - 2


def quantities(frames: list[FrameState]) -> list[tuple[str, float, float]]:
    """(quantity, range m, value) of one object's frames in view (see the docstring)."""
    out: list[tuple[str, float, float]] = []
    for s in frames:
        out.append(("detected", s.range_m, float(s.detected)))
        out.append(("tracked", s.range_m, float(s.track_id is not None)))
        if s.edge_error is not None:
            for name, v in zip(QUANTITIES[2:6], s.edge_error, strict=True):
                out.append((name, s.range_m, v))
        if s.bottom_share is not None:
            out.append(("bottom_cut", s.range_m, s.bottom_share))
    for part in stretches(frames):
        first_det = None
        run_id, run_start, run_len = None, None, 0
        last_hit, miss_start, misses = False, None, 0
        for s in part:
            if s.track_id is None:
                if s.detected and first_det is None:
                    first_det = s.frame
            else:
                if first_det is not None:
                    out.append(("confirmation_delay", s.range_m, float(s.frame - first_det)))
                first_det = None
            if s.track_id is not None and s.track_id == run_id:
                run_len += 1
            else:
                if run_id is not None:
                    out.append(("track_length", run_start, float(run_len)))
                run_id, run_start, run_len = s.track_id, s.range_m, 1
            if s.detected:
                if last_hit and misses:
                    out.append(("miss_run", miss_start, float(misses)))
                last_hit, misses = True, 0
            elif last_hit:
                if not misses:
                    miss_start = s.range_m
                misses += 1
        if run_id is not None:
            out.append(("track_length", run_start, float(run_len)))
    return out


def _v1_edges(model: PerceptionErrorModel, noise, ref) -> tuple:
    """A version 1 model's box error (centre x, bottom, log w, log h) as edge errors."""
    mu = model.noise_mean
    w, h = ref[2] - ref[0], ref[3] - ref[1]
    cx = 0.5 * (ref[0] + ref[2]) + (mu[0] + noise[0]) * w
    bottom = ref[3] + (mu[1] + noise[1]) * h
    nw, nh = w * math.exp(mu[2] + noise[2]), h * math.exp(mu[3] + noise[3])
    return edge_errors(ref, (cx - nw / 2, bottom - nh, cx + nw / 2, bottom))


def _bottom_share(model: PerceptionErrorModel, s: _State, rec: dict, range_m: float,
                  image_height: float) -> float | None:
    """The pem side's ``bottom_cut`` of a tracked frame: the box bottom the sampler draws
    (:func:`~paddysim.pem.sampler.box_bottom`, clipped)
    over the image height, where the amodal box ends below the image."""
    ref = rec.get("amodal_box")
    if ref is None or ref[3] <= image_height or model.edges is None:
        return None
    cls = rec["class_name"]
    bottom = box_bottom(model, s, ref, edge_offsets(model, s, cls, range_m)[3], cls,
                        range_m, image_height)
    return min(max(bottom, 0.0), image_height) / image_height


def replay(run: Run, model: PerceptionErrorModel, rng: np.random.Generator
           ) -> dict[int, list[FrameState]]:
    """The pem side: each actor's ground truth in ``run`` through the model (detection,
    tracker emulation, edge errors), the frames in between out of view."""
    emu = TrackerEmulation(model, rng)
    v1_rho = np.array(model.noise_rho)
    v1_innov = np.sqrt(1.0 - v1_rho ** 2) * np.array(model.noise_std)
    per_actor: dict[int, dict[int, dict]] = defaultdict(dict)
    for f, recs in run.gt.items():
        for rec in recs:
            per_actor[int(rec["actor_id"])][f] = rec
    out: dict[int, list[FrameState]] = {}
    for actor in sorted(per_actor):
        frames = per_actor[actor]
        s = _State()
        seq = []
        for f in range(min(frames), max(frames) + 1):
            u = rng.random(4).tolist()
            z = rng.standard_normal(4).tolist()
            rec = frames.get(f)
            detected = False
            if rec is not None:
                r = run.ground_range(rec)
                detected = detect_draw(model, s, rec["class_name"], rec["posture"], r,
                                       float(rec["visibility"]), u[0])
            else:
                s.seen_before = None
            output = emu.step(s, detected, u)
            if model.edges is not None:
                rho = model.edges.rho
                s.noise = tuple(rho[j] * s.noise[j] + math.sqrt(1 - rho[j] ** 2) * z[j]
                                for j in range(4))
            else:
                s.noise = tuple(v1_rho[j] * s.noise[j] + v1_innov[j] * z[j] for j in range(4))
            if rec is None:
                continue
            err = None
            ref = box_reference(rec)
            if output and ref is not None:
                err = tuple(edge_offsets(model, s, rec["class_name"], r)) \
                    if model.edges is not None else _v1_edges(model, s.noise, ref)
            share = _bottom_share(model, s, rec, r, run.height) if output else None
            seq.append(FrameState(f, rec, r, bins.range_bin(r), detected,
                                  s.track_id if output else None, err, share))
        out[actor] = seq
    return out


def _collect(per_object: dict) -> dict[tuple[str, int], dict]:
    """(quantity, range bin) → {object key: [values]}."""
    out: dict = defaultdict(lambda: defaultdict(list))
    for key, frames in per_object.items():
        for name, r, v in quantities(frames):
            out[(name, _rbin(r))][key].append(v)
    return out


def validate(model: PerceptionErrorModel, paths: list, seed: int = 0,
             min_iou: float = 0.3) -> dict:
    """The per-variable report (a JSON-ready dict; see the module docstring)."""
    real, pem = {}, {}
    for k, p in enumerate(paths):
        run = load_run(p)
        for actor, frames in object_states(run, min_iou).items():
            real[(k, actor)] = frames
        rng = np.random.default_rng([seed, k])
        for actor, frames in replay(run, model, rng).items():
            pem[(k, actor)] = frames
    real_q, pem_q = _collect(real), _collect(pem)
    objects = sorted(real)
    sizes = [len(real[o]) for o in objects]
    one, two = halves(objects, sizes, seed)
    rows = []
    for name in QUANTITIES:
        for b in range(len(RANGE_EDGES) - 1):
            r_obj, p_obj = real_q.get((name, b), {}), pem_q.get((name, b), {})
            r = [v for vs in r_obj.values() for v in vs]
            p = [v for vs in p_obj.values() for v in vs]
            if not r and not p:
                continue
            h1 = [v for o, vs in r_obj.items() if o in one for v in vs]
            h2 = [v for o, vs in r_obj.items() if o in two for v in vs]
            d, floor = ks(p, r), ks(h1, h2)
            judged = len(r) >= MIN_SAMPLES and len(p) >= MIN_SAMPLES
            rows.append({
                "quantity": name, "range_m": [RANGE_EDGES[b], RANGE_EDGES[b + 1]],
                "n_real": len(r), "n_pem": len(p), "n_halves": [len(h1), len(h2)],
                "mean_real": _round(np.mean(r)) if r else None,
                "mean_pem": _round(np.mean(p)) if p else None,
                "ks": _round(d), "wasserstein": _round(wasserstein(p, r)),
                "ks_floor": _round(floor),
                # the same test where it is not judged (fewer samples): indicative only
                "within_floor": bool(d <= floor + MARGIN + 1e-12)
                if math.isfinite(d) and math.isfinite(floor) else None,
                "passes": bool(d <= floor + MARGIN + 1e-12) if judged and
                math.isfinite(d) and math.isfinite(floor) else None})
    judged = [r for r in rows if r["passes"] is not None]
    return {"model": model.source, "model_version": model.version,
            "runs": [str(p) for p in paths], "seed": seed, "range_edges_m": list(RANGE_EDGES),
            "min_samples": MIN_SAMPLES, "margin": MARGIN, "rows": rows,
            "judged": len(judged), "passing": sum(r["passes"] for r in judged),
            "within_floor": sum(1 for r in rows if r["within_floor"]),
            "compared": sum(1 for r in rows if r["within_floor"] is not None)}


def _round(v) -> float | None:
    v = float(v)
    return round(v, 4) if math.isfinite(v) else None


def markdown(report: dict) -> str:
    """The rows as a Markdown table."""
    def fmt(v):
        return "–" if v is None else f"{v:.3f}"

    rows = [[r["quantity"], f"{r['range_m'][0]:g}–{r['range_m'][1]:g}", r["n_real"], r["n_pem"],
             fmt(r["mean_real"]), fmt(r["mean_pem"]), fmt(r["ks"]), fmt(r["ks_floor"]),
             fmt(r["wasserstein"]),
             "–" if r["within_floor"] is None else ("yes" if r["within_floor"] else "no"),
             "–" if r["passes"] is None else ("yes" if r["passes"] else "**no**")]
            for r in report["rows"]]
    return markdown_table(["quantity", "range m", "n real", "n pem", "mean real", "mean pem",
                           "KS(pem, real)", "KS(real, real)", "W1",
                           "within floor + 0.05", "passes (judged)"], rows)


def plot(report: dict, out: Path) -> Path:
    """``out`` (PNG): per quantity, KS(pem, real) and the floor + margin by range bin
    (judged bins solid, others faint)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = 4
    grid = -(-len(QUANTITIES) // cols)
    fig, axes = plt.subplots(grid, cols, figsize=(4 * cols, 3 * grid), sharey=True,
                             squeeze=False)
    for ax in axes.ravel()[len(QUANTITIES):]:
        ax.set_visible(False)
    for ax, name in zip(axes.ravel(), QUANTITIES, strict=False):
        rows = [r for r in report["rows"] if r["quantity"] == name]
        xs = np.arange(len(rows))
        for x, r in zip(xs, rows, strict=True):
            alpha = 1.0 if r["passes"] is not None else 0.3
            colour = "tab:green" if r["passes"] else ("tab:red" if r["passes"] is False
                                                     else "grey")
            ax.bar(x, r["ks"] or 0.0, color=colour, alpha=alpha)
            if r["ks_floor"] is not None:
                ax.plot([x - 0.4, x + 0.4], [r["ks_floor"] + report["margin"]] * 2, "k-")
        ax.set_xticks(xs, [f"{r['range_m'][0]:g}–{r['range_m'][1]:g}" for r in rows],
                      fontsize=7)
        ax.set_title(name, fontsize=9)
    axes[0, 0].set_ylabel("KS(pem, real); line: KS(real, real) + margin")
    fig.suptitle(f"per-variable validation of {Path(report['model']).name}: "
                 f"{report['passing']} of {report['judged']} judged bins pass")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=80)
    plt.close(fig)
    return out
