"""Training the appearance encoder on identity-labelled crops (one folder per identity).

Loss: cosine softmax (Wojke & Bewley 2018, the reference authors' choice), batch-hard
triplet (Hermans et al. 2017), or both summed. With a ``teacher`` (an encoder.pt) a
distillation term, 1 − cos(student, teacher) on the same jittered crops, is added (or is
the whole loss: ``loss="distill"``), so that a smaller network (``widths``,
``stem_stride``) learns the teacher's descriptors. Batches are random crops, or
(``sampler="groups"``) P×K batches built scene by scene: every identity of a scene (a
folder ``<scene>-<actor>``, as ``paddysim dataset --crops`` names them) with K crops each,
so that the hardest negative a triplet sees is a look-alike from the same scene. Some
identities are held out and never trained on; on them the metrics report rank-1 against
all held-out crops and rank-1 / mAP against each query's own scene
(:mod:`perception.appearance.reid_eval`).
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

from perception.appearance.encoder import AppearanceEncoder
from perception.appearance.reid_eval import reid_scores
from perception.errors import InputError
from perception.fileio import write_text_atomic as atomic_write_text

IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp"}
LOSSES = ("cosine-softmax", "triplet", "both", "distill")


@dataclass
class TrainConfig:
    """Training settings; ``input_hw`` (H, W) px is the crop size the encoder sees."""

    epochs: int = 20
    batch_size: int = 64
    lr: float = 1e-3
    loss: str = "cosine-softmax"  # or "triplet", or "both" (summed)
    sampler: str = "random"  # or "groups" (P x K batches of whole scenes)
    crops_per_identity: int = 4  # K of the groups sampler
    init: str | None = None  # start from this encoder.pt
    margin: float = 0.3
    held_out: float = 0.2
    seed: int = 0
    input_hw: tuple[int, int] = (128, 64)
    threads: int | None = None
    teacher: str | None = None  # an encoder.pt whose descriptors the student learns
    distill_weight: float = 1.0
    widths: tuple[int, ...] | None = None  # a new network's stage widths (None: default)
    stem_stride: int = 1  # a new network's stem stride (1 or 2)


@dataclass
class CropIndex:
    """The crop files of ``root/<identity>/*.jpg|png``, read once: ``files`` in order,
    ``labels (N,)`` identity index, ``names`` identity folder names, ``groups (N,)`` scene
    index (the folder name before its last ``-``), ``frames (N,)`` frame index (the file
    stem when it is a number, else the file's rank in its folder)."""

    files: list[Path]
    labels: np.ndarray
    names: list[str]
    groups: np.ndarray
    frames: np.ndarray


@dataclass
class CropSet:
    """A :class:`CropIndex`'s crops read and resized: ``images (N, H, W, 3)`` uint8 RGB
    and the index's ``labels``, ``names``, ``groups`` and ``frames``."""

    images: np.ndarray
    labels: np.ndarray
    names: list[str]
    groups: np.ndarray
    frames: np.ndarray


def index_crops(root: str | Path) -> CropIndex:
    """List ``root``'s identity folders and their images (see :class:`CropIndex`)."""
    root = Path(root)
    if not root.is_dir():
        raise InputError(f"{root}: no such crops folder (expected one sub-folder per identity).")
    names = sorted(p.name for p in root.iterdir() if p.is_dir())
    if len(names) < 3:
        raise InputError(f"{root}: found {len(names)} identity folders; need at least 3.")
    scenes = {s: i for i, s in enumerate(sorted({n.rsplit("-", 1)[0] for n in names}))}
    files: list[Path] = []
    labels, groups, frames = [], [], []
    for label, name in enumerate(names):
        own = sorted(p for p in (root / name).iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        files += own
        labels += [label] * len(own)
        groups += [scenes[name.rsplit("-", 1)[0]]] * len(own)
        frames += [int(f.stem) if f.stem.isdigit() else k for k, f in enumerate(own)]
    if not files:
        raise InputError(f"{root}: no images ({', '.join(sorted(IMAGE_SUFFIXES))}) found.")
    return CropIndex(files, np.array(labels), names, np.array(groups), np.array(frames))


def read_rgb(path: Path) -> np.ndarray:
    """One image file as RGB uint8 ``(H, W, 3)``; an unreadable file is an InputError."""
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise InputError(f"{path}: not a readable image.")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def load_crop_set(root: str | Path, input_hw: tuple[int, int]) -> CropSet:
    """Read ``root/<identity>/*.jpg|png`` resized to ``input_hw`` (see :class:`CropSet`)."""
    index = index_crops(root)
    h, w = input_hw
    images = np.stack([cv2.resize(read_rgb(f), (w, h)) for f in index.files])
    return CropSet(images, index.labels, index.names, index.groups, index.frames)


def load_crops(
    root: str | Path, input_hw: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Crops ``(N, H, W, 3)`` uint8 RGB resized to ``input_hw``, labels ``(N,)``, names."""
    data = load_crop_set(root, input_hw)
    return data.images, data.labels, data.names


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


def _scene_batches(labels: np.ndarray, groups: np.ndarray, batch_size: int, k: int,
                   rng: np.random.Generator) -> list[np.ndarray]:
    """One epoch of P×K batches (indices into ``labels``): scenes in random order, each
    adding all its identities with ``k`` crops each (drawn with replacement when an
    identity has fewer), until a batch holds ``batch_size`` crops or more."""
    by_id = {lab: np.flatnonzero(labels == lab) for lab in np.unique(labels).tolist()}
    id_scene = {lab: int(groups[idx[0]]) for lab, idx in by_id.items()}
    scenes: dict[int, list[int]] = {}
    for lab, sc in id_scene.items():
        scenes.setdefault(sc, []).append(lab)
    batches, current = [], []
    for sc in rng.permutation(sorted(scenes)).tolist():
        for lab in scenes[sc]:
            idx = by_id[lab]
            current.append(rng.choice(idx, size=k, replace=len(idx) < k))
        if sum(len(c) for c in current) >= batch_size:
            batches.append(np.concatenate(current))
            current = []
    return batches


def _jitter(x: torch.Tensor, gen: torch.Generator, shift: int = 4) -> torch.Tensor:
    """Horizontal flips (half) and a random shift of up to ``shift`` px, per batch."""
    flip = torch.rand(len(x), generator=gen) < 0.5
    x = torch.where(flip[:, None, None, None], x.flip(3), x)
    dy, dx = (int(v) for v in torch.randint(-shift, shift + 1, (2,), generator=gen))
    return torch.roll(x, shifts=(dy, dx), dims=(2, 3))


def train(
    crops: np.ndarray,
    labels: np.ndarray,
    config: TrainConfig,
    steps: int | None = None,
    progress: bool = False,
    groups: np.ndarray | None = None,
    frames: np.ndarray | None = None,
) -> tuple[AppearanceEncoder, dict]:
    """Train on the non-held-out identities; returns the encoder and metrics (losses per
    epoch, ``rank1_held_out``, and with ``groups``/``frames`` the scene-gallery scores
    ``reid_held_out``). ``steps`` caps the optimiser steps (tests)."""
    if config.loss not in LOSSES:
        raise InputError(f"loss must be one of {', '.join(LOSSES)}, got {config.loss!r}.")
    if config.loss == "distill" and not config.teacher:
        raise InputError("loss 'distill' needs a teacher encoder (--teacher FILE).")
    if config.sampler not in ("random", "groups"):
        raise InputError(f"sampler must be 'random' or 'groups', got {config.sampler!r}.")
    if config.threads is not None:
        torch.set_num_threads(config.threads)
    groups = np.zeros(len(labels), dtype=int) if groups is None else np.asarray(groups)
    rng = np.random.default_rng(config.seed)
    ids = np.unique(labels)
    n_hold = max(2, int(round(config.held_out * len(ids)))) if len(ids) >= 5 else 0
    held = set(rng.permutation(ids)[:n_hold].tolist())
    scene_ids = {g: np.unique(labels[groups == g]).tolist() for g in np.unique(groups).tolist()}
    if n_hold and len(scene_ids) >= 5:  # hold out whole scenes: look-alikes stay together
        held = set()
        for g in rng.permutation(sorted(scene_ids)).tolist():
            if len(held) >= n_hold:
                break
            held.update(scene_ids[g])
        n_hold = len(held)
    train_mask = np.array([lab not in held for lab in labels.tolist()])
    tr_x, tr_y, tr_g = crops[train_mask], labels[train_mask], groups[train_mask]
    remap = {c: i for i, c in enumerate(np.unique(tr_y).tolist())}
    tr_y = np.array([remap[c] for c in tr_y.tolist()])
    if config.init:
        enc = AppearanceEncoder.from_weights(config.init)
        if tuple(enc.config["input_hw"]) != tuple(config.input_hw):
            raise InputError(f"{config.init}: its crops are {enc.config['input_hw']} px, the "
                             f"training's {list(config.input_hw)}.")
    else:
        arch: dict = {"input_hw": list(config.input_hw), "stem_stride": int(config.stem_stride)}
        if config.widths:
            arch["widths"] = [int(w) for w in config.widths]
        enc = AppearanceEncoder.new(arch, seed=config.seed)
    teacher = _teacher(config, enc)
    head = CosineSoftmax(enc.dim, len(remap))
    params = list(enc.net.parameters()) + (
        list(head.parameters()) if config.loss in ("cosine-softmax", "both") else []
    )
    opt = torch.optim.Adam(params, lr=config.lr)
    gen = torch.Generator().manual_seed(config.seed)
    losses: list[float] = []
    done = 0
    enc.net.train()
    for epoch in range(config.epochs):
        if config.sampler == "groups":
            batches = _scene_batches(tr_y, tr_g, config.batch_size, config.crops_per_identity, rng)
        else:
            perm = torch.randperm(len(tr_x), generator=gen).numpy()
            batches = [perm[i : i + config.batch_size] for i in range(0, len(perm), config.batch_size)]
        total, count = 0.0, 0
        for idx in batches:
            if len(idx) < 2:
                continue
            x = _jitter(enc.preprocess(tr_x[idx]), gen)
            y = torch.from_numpy(tr_y[idx])
            f = enc.net(x)
            loss = torch.zeros(())
            if config.loss in ("triplet", "both"):
                loss = loss + _batch_hard_triplet(f, y, config.margin)
            if config.loss in ("cosine-softmax", "both"):
                loss = loss + nn.functional.cross_entropy(head(f), y)
            if teacher is not None:
                with torch.no_grad():
                    target = teacher.net(x)
                loss = loss + config.distill_weight * (1.0 - (f * target).sum(dim=1)).mean()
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
    metrics["rank1_held_out"] = None
    if n_hold:
        hx, hy = crops[~train_mask], labels[~train_mask]
        feats = embed_all(enc, hx)
        metrics["rank1_held_out"] = rank1(feats, hy)
        if frames is not None:
            metrics["reid_held_out"] = reid_scores(feats, hy, groups[~train_mask],
                                                   np.asarray(frames)[~train_mask])
    return enc, metrics


def _teacher(config: TrainConfig, student: AppearanceEncoder) -> AppearanceEncoder | None:
    """The teacher encoder of ``config`` (None without one), checked against the
    student: the same crop size and descriptor length."""
    if not config.teacher:
        return None
    teacher = AppearanceEncoder.from_weights(config.teacher)
    if tuple(teacher.config["input_hw"]) != tuple(student.config["input_hw"]) or \
            teacher.dim != student.dim:
        raise InputError(f"{config.teacher}: the teacher's crops {teacher.config['input_hw']} "
                         f"px and {teacher.dim}-D descriptors must equal the student's "
                         f"{student.config['input_hw']} px and {student.dim}-D.")
    return teacher  # in eval mode, as every loaded encoder


def embed_all(enc: AppearanceEncoder, images: np.ndarray, batch: int = 256) -> np.ndarray:
    """Descriptors ``(N, dim)`` of crops ``(N, H, W, 3)`` (already at the encoder's size)."""
    if len(images) == 0:
        return np.zeros((0, enc.dim), dtype=np.float32)
    return np.concatenate([enc.embed(images[i : i + batch]) for i in range(0, len(images), batch)])


def train_to_folder(
    crops_dir: str | Path, out_dir: str | Path, config: TrainConfig, quiet: bool = False
) -> dict:
    """Load crops, train, write ``encoder.pt`` and ``metrics.json`` into ``out_dir``."""
    data = load_crop_set(crops_dir, config.input_hw)
    progress = not quiet and sys.stderr.isatty()
    enc, metrics = train(data.images, data.labels, config, progress=progress,
                         groups=data.groups, frames=data.frames)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    enc.save(out / "encoder.pt")
    metrics["config"] = {**asdict(config), "input_hw": list(config.input_hw)}
    metrics["identity_names"] = data.names
    atomic_write_text(out / "metrics.json", json.dumps(metrics, indent=2) + "\n")
    return metrics
