"""Shared fixtures: a tiny synthetic dataset (coloured boxes on a muddy background)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest


def make_dataset(root: Path, n: int = 8, size: tuple[int, int] = (96, 128), seed: int = 0,
                 voc_every: int = 2) -> Path:
    """Write ``n`` images with 1–2 boxes each; every ``voc_every``-th image is labelled in VOC
    XML, the rest in YOLO txt. Person = tall red box, water_buffalo = wide dark box."""
    rng = np.random.default_rng(seed)
    h, w = size
    for d in ("images", "labels", "voc"):
        (root / d).mkdir(parents=True, exist_ok=True)
    (root / "dataset.yaml").write_text("names: [person, water_buffalo]\nsplit: 0.65\nseed: 1\n")
    for i in range(n):
        img = np.full((h, w, 3), (90, 110, 70), np.uint8)
        objs = []
        for _ in range(int(rng.integers(1, 3))):
            cls = int(rng.integers(0, 2))
            bw, bh = (int(rng.integers(10, 20)), int(rng.integers(30, 50))) if cls == 0 else (
                int(rng.integers(40, 60)), int(rng.integers(20, 30)))
            x1, y1 = int(rng.integers(0, w - bw)), int(rng.integers(0, h - bh))
            img[y1:y1 + bh, x1:x1 + bw] = (220, 40, 40) if cls == 0 else (40, 40, 40)
            objs.append((cls, x1, y1, x1 + bw, y1 + bh))
        stem = f"img{i:03d}"
        cv2.imwrite(str(root / "images" / f"{stem}.png"), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
        if voc_every and i % voc_every == 1:
            names = ("person", "water buffalo")
            body = "".join(
                f"<object><name>{names[c]}</name><bndbox><xmin>{a}</xmin><ymin>{b}</ymin>"
                f"<xmax>{x}</xmax><ymax>{y}</ymax></bndbox></object>" for c, a, b, x, y in objs)
            (root / "voc" / f"{stem}.xml").write_text(f"<annotation>{body}</annotation>")
        else:
            lines = [f"{c} {(a + x) / 2 / w:.6f} {(b + y) / 2 / h:.6f} {(x - a) / w:.6f} {(y - b) / h:.6f}"
                     for c, a, b, x, y in objs]
            (root / "labels" / f"{stem}.txt").write_text("\n".join(lines) + "\n")
    return root


@pytest.fixture
def tiny_dataset(tmp_path: Path) -> Path:
    return make_dataset(tmp_path / "data")


@pytest.fixture
def dataset_factory(tmp_path: Path):
    """``make(n, **kw)`` → a fresh tiny dataset of ``n`` images (see :func:`make_dataset`)."""
    return lambda n=8, **kw: make_dataset(tmp_path / f"data-{n}", n=n, **kw)
