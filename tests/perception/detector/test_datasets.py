"""YOLO txt and VOC XML datasets, the seeded split and flips."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from perception.detector.datasets import load_sample, read_dataset, read_datasets, split_samples
from perception.detector.train_data import DetectionDataset, collate
from perception.errors import InputError


def test_both_label_formats_read(tiny_dataset) -> None:
    spec = read_dataset(tiny_dataset)
    assert spec.names == ("person", "water_buffalo") and spec.split == 0.65 and spec.seed == 1
    kinds = {s.label.suffix for s in spec.samples}
    assert kinds == {".txt", ".xml"}
    for s in spec.samples:
        img, boxes = load_sample(s, spec.names)
        assert img.shape == (96, 128, 3) and len(boxes) >= 1
        for c, x1, y1, x2, y2 in boxes:  # the box covers the painted colour
            patch = img[int(y1) + 1:int(y2) - 1, int(x1) + 1:int(x2) - 1]
            colour = (220, 40, 40) if c == 0 else (40, 40, 40)
            assert (patch == colour).all(axis=-1).mean() > 0.5


def test_split_is_seeded_and_65_35(tiny_dataset) -> None:
    spec = read_dataset(tiny_dataset)
    a = split_samples(spec)
    assert a == split_samples(spec)
    assert len(a[0]) == round(0.65 * 8) and len(a[0]) + len(a[1]) == 8
    assert len(split_samples(spec, max_images=4)[0]) == 3


def test_block_split_keeps_runs_of_consecutive_images_together(dataset_factory) -> None:
    """24 images as 6 'episodes' of 4 frames: each episode lands whole on one side."""
    spec = read_dataset(dataset_factory(24))
    train, val = split_samples(spec, block=4)
    episode = {s.image.stem: int(s.image.stem[3:]) // 4 for s in spec.samples}
    train_eps = {episode[s.image.stem] for s in train}
    val_eps = {episode[s.image.stem] for s in val}
    assert not train_eps & val_eps and len(train_eps | val_eps) == 6
    assert (len(train), len(val)) == (16, 8)  # 0.65 × 24 = 15.6 → the boundary at 16
    assert split_samples(spec, block=4) == (train, val)  # seeded
    assert split_samples(spec, block=1) == split_samples(spec)  # the paper's per-image split
    with pytest.raises(InputError, match="--split-block 0"):
        split_samples(spec, block=0)


def test_flips_move_boxes_with_pixels(tiny_dataset) -> None:
    spec = read_dataset(tiny_dataset)
    plain = DetectionDataset(list(spec.samples), spec.names, 128)
    flipped = DetectionDataset(list(spec.samples), spec.names, 128, augment=True, seed=3)
    for i in range(len(plain)):
        img, boxes = flipped[i]
        arr = (img.numpy().transpose(1, 2, 0) * 255).round().astype(np.uint8)
        for c, x1, y1, x2, y2 in boxes.numpy():
            patch = arr[int(y1) + 1:int(y2) - 1, int(x1) + 1:int(x2) - 1]
            colour = (220, 40, 40) if c == 0 else (40, 40, 40)
            assert (patch == colour).all(axis=-1).mean() > 0.5
    images, targets = collate([plain[0], plain[1]])
    assert images.shape == (2, 3, 128, 128) and targets.shape[1] == 6
    assert set(targets[:, 0].tolist()) == {0.0, 1.0}


def test_dataset_errors_name_the_file(tmp_path) -> None:
    with pytest.raises(InputError, match="dataset.yaml"):
        read_dataset(tmp_path)
    (tmp_path / "dataset.yaml").write_text("names: person\n")
    with pytest.raises(InputError, match="names"):
        read_dataset(tmp_path)
    (tmp_path / "dataset.yaml").write_text("names: [person, water_buffalo]\n")
    with pytest.raises(InputError, match="images"):
        read_dataset(tmp_path)


def test_several_datasets_read_as_one(dataset_factory, tmp_path) -> None:
    a, b = dataset_factory(4, seed=1), dataset_factory(6, seed=2)
    merged = read_datasets([a, b])
    assert [s.image for s in merged.samples] == [
        *[s.image for s in read_dataset(a).samples], *[s.image for s in read_dataset(b).samples]]
    assert merged.seed == read_dataset(a).seed and merged.root == a
    other = tmp_path / "other"
    other.mkdir()
    (other / "dataset.yaml").write_text("names: [water_buffalo, person]\n")
    (other / "images").mkdir()
    shutil.copy(b / "images" / "img000.png", other / "images" / "img000.png")
    (other / "labels").mkdir()
    with pytest.raises(InputError, match="field 'names'.*same classes"):
        read_datasets([a, other])
