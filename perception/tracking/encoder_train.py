"""Training the appearance encoder on identity-labelled crops (one folder per identity).

Loss: cosine softmax (Wojke & Bewley 2018, the reference authors' choice) or batch-hard
triplet. Some identities are held out and never trained on; re-identification rank-1 on
them (each crop as query against all other held-out crops, cosine distance) is reported.
"""

from __future__ import annotations

import json
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np
import torch
from torch import nn

from perception.errors import InputError
from perception.fileio import write_text_atomic as atomic_write_text
from perception.tracking.encoder import AppearanceEncoder

IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp"}


@dataclass
class TrainConfig:
    """Training settings; ``input_hw`` (H, W) px is the crop size the encoder sees."""

    epochs: int = 20
    batch_size: int = 64
    lr: float = 1e-3
    loss: str = "cosine-softmax"  # or "triplet"
    margin: float = 0.3
    held_out: float = 0.2
    seed: int = 0
    input_hw: tuple[int, int] = (128, 64)
    threads: int | None = None


def load_crops(
    root: str | Path, input_hw: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Crops ``(N, H, W, 3)`` uint8 RGB resized to ``input_hw``, labels ``(N,)``, names."""
    root = Path(root)
    if not root.is_dir():
        raise InputError(f"{root}: no such crops folder (expected one sub-folder per identity).")
    names = sorted(p.name for p in root.iterdir() if p.is_dir())
    if len(names) < 3:
        raise InputError(f"{root}: found {len(names)} identity folders; need at least 3.")
    h, w = input_hw
    crops, labels = [], []
    for label, name in enumerate(names):
        files = sorted(p for p in (root / name).iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        for f in files:
            img = cv2.imread(str(f), cv2.IMREAD_COLOR)
            if img is None:
                raise InputError(f"{f}: not a readable image.")
            crops.append(cv2.resize(cv2.cvtColor(img, cv2.COLOR_BGR2RGB), (w, h)))
            labels.append(label)
    if not crops:
        raise InputError(f"{root}: no images ({', '.join(sorted(IMAGE_SUFFIXES))}) found.")
    return np.stack(crops), np.array(labels), names


def rank1(features: np.ndarray, labels: np.ndarray) -> float:
    """Fraction of crops whose nearest other crop (cosine) has the same identity."""
    if len(features) < 2:
        return float("nan")
    sim = features @ features.T
    np.fill_diagonal(sim, -np.inf)
    return float(np.mean(labels[np.argmax(sim, axis=1)] == labels))


def _batch_hard_triplet(f: torch.Tensor, y: torch.Tensor, margin: float) -> torch.Tensor:
    d = 1.0 - f @ f.T
    same = y[:, None] == y[None, :]
    pos = torch.where(same, d, torch.full_like(d, -1.0)).max(dim=1).values
    neg = torch.where(~same, d, torch.full_like(d, 3.0)).min(dim=1).values
    return torch.relu(pos - neg + margin).mean()


class CosineSoftmax(nn.Module):
    """Classifier ``κ · cos(f, w_c)`` with a learnt scale κ (softplus)."""

    def __init__(self, dim: int, classes: int) -> None:
        super().__init__()
        self.weight = nn.Parameter(torch.randn(classes, dim) * 0.01)
        self.raw_scale = nn.Parameter(torch.tensor(3.0))

    def forward(self, f: torch.Tensor) -> torch.Tensor:
        w = nn.functional.normalize(self.weight, dim=1)
        return nn.functional.softplus(self.raw_scale) * (f @ w.T)


def train(
    crops: np.ndarray,
    labels: np.ndarray,
    config: TrainConfig,
    steps: int | None = None,
    progress: bool = False,
) -> tuple[AppearanceEncoder, dict]:
    """Train on the non-held-out identities; returns the encoder and metrics (losses per
    epoch, ``rank1_held_out``). ``steps`` caps the optimiser steps (tests)."""
    if config.loss not in ("cosine-softmax", "triplet"):
        raise InputError(f"loss must be 'cosine-softmax' or 'triplet', got {config.loss!r}.")
    if config.threads is not None:
        torch.set_num_threads(config.threads)
    rng = np.random.default_rng(config.seed)
    ids = np.unique(labels)
    n_hold = max(2, int(round(config.held_out * len(ids)))) if len(ids) >= 5 else 0
    held = set(rng.permutation(ids)[:n_hold].tolist())
    train_mask = np.array([lab not in held for lab in labels.tolist()])
    tr_x, tr_y = crops[train_mask], labels[train_mask]
    remap = {c: i for i, c in enumerate(np.unique(tr_y).tolist())}
    tr_y = np.array([remap[c] for c in tr_y.tolist()])
    enc = AppearanceEncoder.new({"input_hw": list(config.input_hw)}, seed=config.seed)
    head = CosineSoftmax(enc.dim, len(remap))
    params = list(enc.net.parameters()) + (
        list(head.parameters()) if config.loss != "triplet" else []
    )
    opt = torch.optim.Adam(params, lr=config.lr)
    gen = torch.Generator().manual_seed(config.seed)
    losses: list[float] = []
    done = 0
    enc.net.train()
    for epoch in range(config.epochs):
        perm = torch.randperm(len(tr_x), generator=gen).numpy()
        total, count = 0.0, 0
        for start in range(0, len(perm), config.batch_size):
            idx = perm[start : start + config.batch_size]
            if len(idx) < 2:
                continue
            x = enc.preprocess(tr_x[idx])
            flip = torch.rand(len(idx), generator=gen) < 0.5
            x = torch.where(flip[:, None, None, None], x.flip(3), x)
            y = torch.from_numpy(tr_y[idx])
            f = enc.net(x)
            if config.loss == "triplet":
                loss = _batch_hard_triplet(f, y, config.margin)
            else:
                loss = nn.functional.cross_entropy(head(f), y)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(idx)
            count += len(idx)
            done += 1
            if steps is not None and done >= steps:
                break
        losses.append(total / max(count, 1))
        if progress:
            print(f"epoch {epoch + 1}/{config.epochs}  loss {losses[-1]:.4f}", file=sys.stderr)
        if steps is not None and done >= steps:
            break
    enc.net.eval()
    metrics = {
        "loss_per_epoch": losses,
        "identities": int(len(ids)),
        "held_out_identities": int(n_hold),
        "train_crops": int(len(tr_x)),
    }
    if n_hold:
        hx, hy = crops[~train_mask], labels[~train_mask]
        feats = np.concatenate([enc.embed(hx[i : i + 256]) for i in range(0, len(hx), 256)])
        metrics["rank1_held_out"] = rank1(feats, hy)
    else:
        metrics["rank1_held_out"] = None
    return enc, metrics


def train_to_folder(
    crops_dir: str | Path, out_dir: str | Path, config: TrainConfig, quiet: bool = False
) -> dict:
    """Load crops, train, write ``encoder.pt`` and ``metrics.json`` into ``out_dir``."""
    crops, labels, names = load_crops(crops_dir, config.input_hw)
    progress = not quiet and sys.stderr.isatty()
    enc, metrics = train(crops, labels, config, progress=progress)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    enc.save(out / "encoder.pt")
    metrics["config"] = {**asdict(config), "input_hw": list(config.input_hw)}
    metrics["identity_names"] = names
    atomic_write_text(out / "metrics.json", json.dumps(metrics, indent=2) + "\n")
    return metrics
