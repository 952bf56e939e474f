"""The oracle detector: ground-truth visible boxes with configurable noise, misses and
false positives — to score the tracker alone (``--detector oracle``).

With the defaults (no noise, no misses, no false positives) it returns exactly the
ground-truth boxes that the scorer counts (visibility and height above the thresholds).
Every random draw comes from the generator it is given (the scenario's seed).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from perception.metrics.score import MIN_HEIGHT, MIN_VISIBILITY
from perception.settings import Group, Setting, validate

ORACLE = Group("oracle", "the oracle detector (--detector oracle): ground truth with noise, "
               "misses and false positives", {
    "box_noise": Setting("float", 0.0, "sigma of each box edge, as a fraction of the box size",
                         minimum=0.0, maximum=1.0),
    "miss_rate": Setting("float", 0.0, "probability a box is dropped", minimum=0.0,
                         maximum=1.0),
    "false_positives": Setting("float", 0.0, "mean spurious boxes per frame (Poisson)",
                               minimum=0.0, maximum=100.0),
    "score": Setting("float", 0.95, "the confidence given to every box", minimum=0.0,
                     maximum=1.0),
    "min_visibility": Setting("float", MIN_VISIBILITY, "ground truth less visible is not "
                              "reported (as the scorer ignores it)", minimum=0.0, maximum=1.0),
    "min_height": Setting("float", MIN_HEIGHT, "ground truth lower is not reported",
                          unit="px", minimum=0.0, maximum=100_000.0),
})


def _default(name: str):
    return field(default=ORACLE.settings[name].default)


@dataclass
class OracleConfig:
    """The :data:`ORACLE` settings: ``box_noise``: σ of each box edge as a fraction of the
    box size; ``miss_rate``: probability a box is dropped; ``false_positives``: mean
    spurious boxes per frame (Poisson); ``score``: the confidence given to every box;
    ``min_visibility`` and ``min_height`` (px): ground truth below is not reported (as the
    scorer ignores it). Values out of range are an InputError."""

    box_noise: float = _default("box_noise")
    miss_rate: float = _default("miss_rate")
    false_positives: float = _default("false_positives")
    score: float = _default("score")
    min_visibility: float = _default("min_visibility")
    min_height: float = _default("min_height")

    def __post_init__(self) -> None:
        validate(ORACLE, {f.name: getattr(self, f.name) for f in fields(self)},
                 "oracle settings")


class OracleDetector:
    """Call with the frame's image size and ground truth; returns (N, 6) detections
    x1, y1, x2, y2, score, class (model indices)."""

    def __init__(self, config: OracleConfig, rng: np.random.Generator) -> None:
        self.config, self.rng = config, rng

    def __call__(self, width: int, height: int, gts: list) -> np.ndarray:
        cfg, rng = self.config, self.rng
        rows = []
        for g in gts:
            box = g.visible_box
            if box is None or g.visibility < cfg.min_visibility or box[3] - box[1] < cfg.min_height:
                continue
            # draw both numbers always, so that the stream does not depend on the settings
            miss, noise = rng.random(), rng.normal(0.0, 1.0, 4)
            if miss < cfg.miss_rate:
                continue
            w, h = box[2] - box[0], box[3] - box[1]
            jitter = noise * cfg.box_noise * np.array([w, h, w, h])
            x1, y1, x2, y2 = np.array(box) + jitter
            x1, x2 = np.clip(sorted((x1, x2)), 0, width)
            y1, y2 = np.clip(sorted((y1, y2)), 0, height)
            if x2 - x1 >= 1 and y2 - y1 >= 1:
                rows.append([x1, y1, x2, y2, cfg.score, g.class_id])
        for _ in range(rng.poisson(cfg.false_positives) if cfg.false_positives > 0 else 0):
            w, h = rng.uniform(15, 80), rng.uniform(30, 160)
            x1, y1 = rng.uniform(0, width - w), rng.uniform(height * 0.2, height - h)
            rows.append([x1, y1, x1 + w, y1 + h, cfg.score * rng.uniform(0.5, 1.0),
                         int(rng.integers(2))])
        return np.array(rows, np.float32).reshape(-1, 6)
