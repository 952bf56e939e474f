"""Detection datasets in LabelImg's two formats: YOLO txt and Pascal VOC XML.

Layout::

    DIR/dataset.yaml        names: [person, water_buffalo]; optional split (train
                            fraction, default 0.65) and seed (default 0)
    DIR/images/*.jpg|png
    DIR/labels/<stem>.txt   YOLO: "class cx cy w h" per line, normalised to [0, 1]
    DIR/voc/<stem>.xml      or DIR/Annotations/<stem>.xml: Pascal VOC boxes in pixels

YOLO labels win when both exist for an image; an image with no label file has no objects.
Boxes come out as float32 ``(N, 5)`` rows ``class, x1, y1, x2, y2`` in original pixels.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from perception.errors import InputError
from perception.yamlio import read_text_checked, read_yaml

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp")
VOC_DIRS = ("voc", "Annotations")
LABEL_MAX_BYTES = 4 << 20  # 4 MiB: one image's label file


@dataclass(frozen=True)
class Sample:
    """One labelled image: its path and its label file (or ``None``)."""

    image: Path
    label: Path | None


@dataclass(frozen=True)
class DatasetSpec:
    """What ``dataset.yaml`` says plus the samples found on disk."""

    root: Path
    names: tuple[str, ...]
    split: float
    seed: int
    samples: tuple[Sample, ...]


def _norm_name(name: str) -> str:
    return name.strip().lower().replace(" ", "_").replace("-", "_")


def _names(meta_path: Path, meta: dict) -> list[str]:
    names = meta.get("names")
    if isinstance(names, dict):  # {0: person, 1: water_buffalo}
        keys = list(names)
        if not all(isinstance(k, int) and not isinstance(k, bool) for k in keys) or \
                sorted(keys) != list(range(len(keys))):
            raise InputError(f"{meta_path}: field 'names' as a mapping must number its classes "
                             f"0, 1, ... {len(keys) - 1}, got keys {keys!r:.80}.")
        names = [names[k] for k in range(len(keys))]
    if not isinstance(names, list) or not names or not all(isinstance(n, str) and n.strip()
                                                           for n in names):
        raise InputError(f"{meta_path}: field 'names' must be a list of class names, e.g. "
                         "[person, water_buffalo].")
    if len({_norm_name(n) for n in names}) != len(names):
        raise InputError(f"{meta_path}: field 'names' is {names!r:.80}; each class must be "
                         "named once.")
    nc = meta.get("nc", len(names))
    if nc != len(names) or isinstance(nc, bool):
        raise InputError(f"{meta_path}: field 'nc' is {nc!r:.40} but 'names' lists "
                         f"{len(names)} classes.")
    return names


def read_dataset(root: str | Path) -> DatasetSpec:
    """Read ``root/dataset.yaml`` (through :func:`perception.yamlio.read_yaml`: UTF-8, at
    most 1 MiB, no alias bombs) and pair every image with its label file.

    ``names`` is a list of class names (or a mapping 0, 1, ... → name), optional ``nc`` must
    count them, ``split`` is the training fraction in (0, 1) (default 0.65) and ``seed`` an
    integer >= 0 (default 0); other keys (how the data was made) are kept out of the way.
    """
    root = Path(root)
    meta_path = root / "dataset.yaml"
    if not meta_path.is_file():
        raise InputError(f"{meta_path}: dataset description not found (expected keys 'names', optional 'split', 'seed').")
    meta, _ = read_yaml(meta_path, "dataset description")
    if meta is None:
        meta = {}
    if not isinstance(meta, dict):
        raise InputError(f"{meta_path}: a dataset description is a mapping of keys (names, "
                         f"split, seed), not a {type(meta).__name__}.")
    names = _names(meta_path, meta)
    split = meta.get("split", 0.65)
    if isinstance(split, bool) or not isinstance(split, int | float) or not 0.0 < float(split) < 1.0:
        raise InputError(f"{meta_path}: field 'split' must be the training fraction in (0, 1), got {split!r:.40}.")
    seed = meta.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"{meta_path}: field 'seed' must be an integer >= 0, got {seed!r:.40}.")
    image_dir = root / "images"
    images = sorted(p for p in image_dir.glob("*") if p.suffix.lower() in IMAGE_SUFFIXES) if image_dir.is_dir() else []
    if not images:
        raise InputError(f"{image_dir}: no images (*.jpg, *.png) found.")
    label_dirs = [root / "labels"] + [root / d for d in VOC_DIRS]
    if not any(d.is_dir() for d in label_dirs):
        raise InputError(f"{root}: no labels/ (YOLO txt) or voc/ / Annotations/ (VOC XML) folder.")
    samples = []
    for img in images:
        label = None
        for d, suffix in ((label_dirs[0], ".txt"), (label_dirs[1], ".xml"), (label_dirs[2], ".xml")):
            if (d / f"{img.stem}{suffix}").is_file():
                label = d / f"{img.stem}{suffix}"
                break
        samples.append(Sample(img, label))
    return DatasetSpec(root, tuple(names), float(split), seed, tuple(samples))


def read_datasets(roots: str | Path | list[str | Path] | tuple[str | Path, ...]) -> DatasetSpec:
    """One dataset, or several read as one: their samples in the order given (each folder's
    in file-name order), the first folder's ``split`` and ``seed``. Every folder must name
    the same classes in the same order."""
    if isinstance(roots, str | Path):
        return read_dataset(roots)
    specs = [read_dataset(r) for r in roots]
    if not specs:
        raise InputError("--data: no dataset folder given.")
    for spec in specs[1:]:
        if spec.names != specs[0].names:
            raise InputError(f"{spec.root / 'dataset.yaml'}: field 'names' is {list(spec.names)}, "
                             f"but {specs[0].root / 'dataset.yaml'} has {list(specs[0].names)}; "
                             "datasets trained together must name the same classes in order.")
    first = specs[0]
    samples = tuple(s for spec in specs for s in spec.samples)
    return DatasetSpec(first.root, first.names, first.split, first.seed, samples)


def read_yolo_labels(path: Path, width: int, height: int, num_classes: int) -> np.ndarray:
    """YOLO txt → ``(N, 5)`` ``class, x1, y1, x2, y2`` in pixels of a ``width × height`` image.

    Each line is ``class cx cy w h``: an integer class in ``0 .. num_classes - 1`` and four
    finite numbers normalised to ``[0, 1]``; anything else (more fields, too, as segment or
    keypoint labels have) is an InputError naming the file and line.
    """
    rows = []
    text = read_text_checked(path, "YOLO label", LABEL_MAX_BYTES)
    for lineno, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        parts = line.split()
        if len(parts) != 5:
            raise InputError(f"{path}: line {lineno} should be 'class cx cy w h' (5 fields), "
                             f"got {len(parts)}: {line[:80]!r}.")
        try:
            cls, cx, cy, w, h = int(parts[0]), *map(float, parts[1:5])
        except ValueError:
            raise InputError(f"{path}: line {lineno} should be 'class cx cy w h', got {line[:80]!r}.") from None
        if not 0 <= cls < num_classes:
            raise InputError(f"{path}: line {lineno}: class {cls} is outside 0..{num_classes - 1}.")
        for field, value in (("cx", cx), ("cy", cy), ("w", w), ("h", h)):
            if not (math.isfinite(value) and 0.0 <= value <= 1.0):
                raise InputError(f"{path}: line {lineno}: field '{field}' is {value!r}; YOLO "
                                 "labels are normalised to the image, 0 to 1.")
        rows.append([cls, (cx - w / 2) * width, (cy - h / 2) * height, (cx + w / 2) * width, (cy + h / 2) * height])
    return np.array(rows, dtype=np.float32).reshape(-1, 5)


def read_voc_labels(path: Path, names: tuple[str, ...]) -> np.ndarray:
    """Pascal VOC XML → ``(N, 5)`` ``class, x1, y1, x2, y2`` in pixels.

    Objects whose name is not among ``names`` are skipped (VOC files may label more
    classes); an object of a known class needs a ``bndbox`` of finite ``xmin <= xmax`` and
    ``ymin <= ymax`` (pixels), else InputError naming the file and the object.
    """
    data = _read_bytes(path, "VOC label", LABEL_MAX_BYTES)
    try:
        root = ET.fromstring(data)
    except ET.ParseError as err:
        raise InputError(f"{path}: not valid XML ({err}).") from None
    index = {_norm_name(n): i for i, n in enumerate(names)}
    rows = []
    for k, obj in enumerate(root.iter("object"), 1):
        name = _norm_name(obj.findtext("name", ""))
        if name not in index:
            continue
        box = obj.find("bndbox")
        if box is None:
            raise InputError(f"{path}: object {k} ({name!r}) has no bndbox.")
        try:
            coords = [float(box.findtext(key, "")) for key in ("xmin", "ymin", "xmax", "ymax")]
        except ValueError:
            raise InputError(f"{path}: object {k} ({name!r}) has a bndbox without numeric xmin/ymin/xmax/ymax.") from None
        if not all(math.isfinite(c) for c in coords) or coords[2] < coords[0] or \
                coords[3] < coords[1]:
            raise InputError(f"{path}: object {k} ({name!r}): bndbox {coords}; expected finite "
                             "pixels with xmin <= xmax and ymin <= ymax.")
        rows.append([index[name], *coords])
    return np.array(rows, dtype=np.float32).reshape(-1, 5)


def _read_bytes(path: Path, what: str, limit: int) -> bytes:
    try:
        size = path.stat().st_size
        if size > limit:
            raise InputError(f"{path}: {size} bytes; a {what} file may hold at most {limit}.")
        return path.read_bytes()
    except OSError as err:
        raise InputError(f"{path}: cannot read this {what} file ({err.strerror}).") from None


def load_sample(sample: Sample, names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """``(RGB uint8 (H, W, 3), boxes (N, 5))`` for one sample; boxes clipped to the image."""
    bgr = cv2.imread(str(sample.image), cv2.IMREAD_COLOR)
    if bgr is None:
        raise InputError(f"{sample.image}: could not be decoded as an image.")
    image = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    h, w = image.shape[:2]
    if sample.label is None:
        boxes = np.zeros((0, 5), dtype=np.float32)
    elif sample.label.suffix == ".txt":
        boxes = read_yolo_labels(sample.label, w, h, len(names))
    else:
        boxes = read_voc_labels(sample.label, names)
    boxes[:, [1, 3]] = boxes[:, [1, 3]].clip(0, w)
    boxes[:, [2, 4]] = boxes[:, [2, 4]].clip(0, h)
    keep = (boxes[:, 3] - boxes[:, 1] >= 1) & (boxes[:, 4] - boxes[:, 2] >= 1)
    return image, boxes[keep]


def split_samples(spec: DatasetSpec, max_images: int | None = None, block: int = 1,
                  val_images: int | None = None) -> tuple[list[Sample], list[Sample]]:
    """Seeded shuffle, optional cap, then the train / validation split (≥ 1 image each).

    ``block`` > 1 shuffles runs of ``block`` consecutive images (in file-name order) instead
    of single images, so that a run lands whole on one side: frames cut from one video
    clip or one simulated episode are near-duplicates, and with a per-image split the
    validation loss would partly measure memorisation. ``paddysim dataset`` numbers each
    episode's frames consecutively, so ``block = --frames-per-episode`` splits by episode.
    The cap (``max_images``) then takes whole runs too, the last one possibly cut.
    ``val_images``, when given, sets the validation size (about that many images, whole
    runs) instead of the ``split`` fraction.
    """
    if block < 1:
        raise InputError(f"--split-block {block}: must be at least 1 image.")
    runs = [spec.samples[i:i + block] for i in range(0, len(spec.samples), block)]
    order = np.random.default_rng(spec.seed).permutation(len(runs))
    samples = [s for i in order for s in runs[i]]
    if max_images is not None:
        samples = samples[:max_images]
    if len(samples) < 2:
        raise InputError(f"{spec.root}: need at least 2 images for a train/validation split, got {len(samples)}.")
    if val_images is not None and val_images < 1:
        raise InputError(f"--val-images {val_images}: must be at least 1 image.")
    wanted = (len(samples) - val_images if val_images is not None
              else int(round(spec.split * len(samples))))
    n_train = min(len(samples) - 1, max(1, wanted))
    if block > 1:  # move the cut to the nearest run boundary, keeping ≥ 1 image each side
        ends = np.cumsum([len(runs[i]) for i in order])
        ends = ends[ends <= len(samples) - 1]
        if len(ends):
            n_train = int(ends[np.argmin(np.abs(ends - n_train))])
    return samples[:n_train], samples[n_train:]


def image_size(path: Path) -> tuple[int, int]:
    """``(width, height)`` of an image file, read from its header only."""
    from PIL import Image

    try:
        with Image.open(path) as im:
            return im.size
    except (OSError, ValueError, Image.DecompressionBombError) as err:
        raise InputError(f"{path}: could not be read as an image ({err}).") from None


def letterboxed_sizes(samples: list[Sample], names: tuple[str, ...], size: int) -> np.ndarray:
    """All label boxes' ``(w, h)`` in pixels of a ``size`` letterboxed input → ``(N, 2)``."""
    out = []
    for s in samples:
        if s.label is None:
            continue
        w, h = image_size(s.image)
        if s.label.suffix == ".txt":
            boxes = read_yolo_labels(s.label, w, h, len(names))
        else:
            boxes = read_voc_labels(s.label, names)
        wh = (boxes[:, 3:5] - boxes[:, 1:3]) * min(size / w, size / h)
        out.append(wh[(wh > 0).all(axis=1)])
    return np.concatenate(out) if out else np.zeros((0, 2), dtype=np.float32)
