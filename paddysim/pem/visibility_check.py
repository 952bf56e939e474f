"""How well the sampler's geometry stands in for the renderer: ``paddysim pem
visibility-check``.

Runs the avoidance env with rendering on, and every step compares, per actor in view:

- the visibility stand-in (:func:`paddysim.pem.visibility.stand_in`) and the version 1
  in-image share against the renderer's visibility (seen / silhouette pixels);
- the sampler's reference box (the projected cylinder, :func:`cylinder_box`) against the
  amodal box the fit measures edge errors from: the edge offsets in units of the amodal
  box's width and height, by range bin (both unclipped, so rows cut by the image count) (a mean offset here is a bias the sampler would add
  on top of the fitted ones).
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np

from paddysim.pem import bins
from paddysim.pem.edges import edge_errors
from paddysim.pem.sampler import cylinder_box
from paddysim.pem.visibility import stand_in


def samples(scenario: str, seed: int, steps: int, action=(1.0, 0.0)) -> list[dict]:
    """Per actor and step in view: rendered and stand-in visibilities, the amodal and the
    cylinder box, the range (m) — one episode of ``steps`` steps at a constant action."""
    from paddysim.envs.paddy_avoid import PaddyAvoidEnv
    from paddysim.sensors import groundtruth

    env = PaddyAvoidEnv(scenario=scenario, obs="ground_truth", render_mode="rgb_array")
    out = []
    try:
        env.reset(seed=seed)
        world = env.world
        cam = world.camera_cfg
        for _ in range(steps):
            _, _, done, trunc, _ = env.step(np.array(action, np.float32))
            frame = world.render()
            gts = {g.actor_id: g for g in groundtruth.compute(frame, world.actors,
                                                              world.uid_to_actor)}
            pose, K = frame.world_from_camera, frame.K
            boxes = [cylinder_box(K, pose, a.motion.x, a.motion.y, 0.7 * a.radius, a.height)
                     for a in world.actors]
            ranges = [math.hypot(a.motion.x - pose[0, 3], a.motion.y - pose[1, 3])
                      for a in world.actors]
            vis = stand_in(boxes, ranges, cam.width, cam.height)
            for i, a in enumerate(world.actors):
                g, b = gts.get(a.actor_id), boxes[i]
                if g is None or b is None or vis[i] <= 0:
                    continue
                area = (b[2] - b[0]) * (b[3] - b[1])
                inside = (min(b[2], cam.width) - max(b[0], 0)) * \
                    (min(b[3], cam.height) - max(b[1], 0)) / area
                out.append({"class": a.class_name, "range_m": ranges[i],
                            "rendered": g.visibility, "stand_in": vis[i],
                            "in_image": inside, "truncation": g.truncation,
                            "amodal": g.amodal_box, "cylinder": b})
            if done or trunc:
                break
    finally:
        env.close()
    return out


def summarise(rows: list[dict]) -> dict:
    """Visibility errors (stand-in and in-image share vs rendered: mean, mean absolute,
    correlation, and the share of rendered < 0.75 the stand-in finds) and the cylinder's
    edge offsets against the amodal box by range bin (untruncated rows)."""
    out: dict = {"samples": len(rows)}
    if not rows:
        return out
    r = np.array([x["rendered"] for x in rows])
    for key in ("stand_in", "in_image"):
        s = np.array([x[key] for x in rows])
        occluded = r < 0.75
        out[key] = {"bias": round(float(np.mean(s - r)), 4),
                    "mae": round(float(np.mean(np.abs(s - r))), 4),
                    "corr": round(float(np.corrcoef(s, r)[0, 1]), 4) if s.std() and r.std()
                    else None,
                    "rendered_below_0.75": int(occluded.sum()),
                    "found_below_0.75": int((occluded & (s < 0.75)).sum())}
    # both boxes are unclipped projections, so truncated rows count too (they are most
    # of the near ones, where the bottom edge matters)
    by_bin: dict = defaultdict(list)
    for x in rows:
        by_bin[(x["class"], bins.range_bin(x["range_m"]))].append(
            edge_errors(x["amodal"], x["cylinder"]))
    # the ``geometry`` section of a version 2 pem.json (``pem fit --geometry``)
    # the offsets are geometry (smooth in range, little spread), so a few samples do; the
    # near bins, where they matter most, are crossed in a few frames
    out["geometry"] = {"reference": "projected cylinder vs amodal box", "min_samples": 2,
                       "cells": [
        {"class": c, "range_bin": b, "range_m": [bins.RANGE_EDGES[b], bins.RANGE_EDGES[b + 1]],
         "samples": len(v), "mean": [round(float(m), 4) for m in np.mean(v, axis=0)]}
        for (c, b), v in sorted(by_bin.items())]}
    return out
