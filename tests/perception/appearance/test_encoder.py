"""Appearance descriptors: the trainable CNN and the colour-histogram fallback."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from perception.appearance.encoder_train import TrainConfig, load_crops, train
from perception.errors import InputError
from perception.tracking import AppearanceEncoder, HistogramEncoder

HW = (32, 16)


def _crops(n_ids: int = 6, per_id: int = 8, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Identities = a random top colour and bottom colour, plus pixel noise."""
    rng = np.random.default_rng(seed)
    crops, labels = [], []
    for i in range(n_ids):
        top, bottom = rng.integers(0, 256, 3), rng.integers(0, 256, 3)
        for _ in range(per_id):
            img = np.empty((*HW, 3))
            img[: HW[0] // 2], img[HW[0] // 2 :] = top, bottom
            img += rng.normal(0, 20, img.shape)
            crops.append(np.clip(img, 0, 255).astype(np.uint8))
            labels.append(i)
    return np.stack(crops), np.array(labels)


@pytest.mark.parametrize("loss", ["cosine-softmax", "triplet"])
def test_training_lowers_the_loss(loss: str) -> None:
    torch.set_num_threads(1)
    x, y = _crops()
    cfg = TrainConfig(epochs=12, batch_size=24, lr=3e-3, loss=loss, input_hw=HW, held_out=0.34)
    enc, metrics = train(x, y, cfg)
    losses = metrics["loss_per_epoch"]
    assert losses[-1] < 0.7 * losses[0], losses
    assert metrics["held_out_identities"] == 2 and 0.0 <= metrics["rank1_held_out"] <= 1.0


def test_save_load_round_trip_and_bad_files(tmp_path: Path) -> None:
    enc = AppearanceEncoder.new({"input_hw": list(HW)}, seed=1)
    image = np.random.default_rng(0).integers(0, 256, (120, 160, 3), dtype=np.uint8)
    boxes = np.array([[10, 10, 50, 100], [60, 20, 90, 110], [500, 500, 600, 600]], float)
    a = enc(image, boxes)
    assert a.shape == (3, 128) and a.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), 1.0, rtol=1e-5)
    enc.save(tmp_path / "enc.pt")
    b = AppearanceEncoder.from_weights(tmp_path / "enc.pt", threads=1)(image, boxes)
    np.testing.assert_array_equal(a, b)
    (tmp_path / "junk.pt").write_bytes(b"not a zip")
    with pytest.raises(InputError, match="junk.pt"):
        AppearanceEncoder.from_weights(tmp_path / "junk.pt")
    torch.save({"format": "something-else"}, tmp_path / "other.pt")
    with pytest.raises(InputError, match="format"):
        AppearanceEncoder.from_weights(tmp_path / "other.pt")
    with pytest.raises(InputError, match="no such"):
        AppearanceEncoder.from_weights(tmp_path / "none.pt")


def test_load_crops_folder(tmp_path: Path) -> None:
    x, y = _crops(n_ids=3, per_id=2)
    for i, (img, lab) in enumerate(zip(x, y, strict=True)):
        (tmp_path / f"id{lab}").mkdir(exist_ok=True)
        cv2.imwrite(str(tmp_path / f"id{lab}" / f"{i}.png"), img[:, :, ::-1])
    crops, labels, names = load_crops(tmp_path, HW)
    assert crops.shape == (6, *HW, 3) and names == ["id0", "id1", "id2"]
    np.testing.assert_array_equal(crops[0], x[0])
    with pytest.raises(InputError, match="identity folders"):
        load_crops(tmp_path / "id0", HW)


def test_histogram_descriptor() -> None:
    image = np.zeros((100, 100, 3), np.uint8)
    image[:, :50] = (200, 30, 30)
    image[:, 50:] = (30, 30, 200)
    boxes = np.array([[0, 0, 40, 100], [5, 0, 45, 100], [60, 0, 100, 100], [200, 200, 210, 210]])
    d = HistogramEncoder()(image, boxes)
    assert d.shape == (4, 128) and d.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, rtol=1e-5)
    assert d[0] @ d[1] > 0.99 and d[0] @ d[2] < 0.5


def test_train_encoder_cli(tmp_path: Path) -> None:
    from perception.cli import main

    x, y = _crops(n_ids=5, per_id=3)
    for i, (img, lab) in enumerate(zip(x, y, strict=True)):
        (tmp_path / "crops" / f"id{lab}").mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(tmp_path / "crops" / f"id{lab}" / f"{i}.png"), img[:, :, ::-1])
    args = ["train-encoder", "--crops", str(tmp_path / "crops"), "--out", str(tmp_path / "out")]
    assert main([*args, "--epochs", "1", "--threads", "1", "--quiet"]) == 0
    enc = AppearanceEncoder.from_weights(tmp_path / "out" / "encoder.pt")
    assert enc.dim == 128 and (tmp_path / "out" / "metrics.json").is_file()
    assert main(["train-encoder", "--crops", str(tmp_path / "nope"), "--out", str(tmp_path)]) == 2


def test_scene_batches_hold_whole_scenes_with_k_crops_each() -> None:
    from perception.appearance.encoder_train import _scene_batches

    labels = np.repeat(np.arange(6), [5, 2, 6, 3, 4, 8])  # identity 1 has fewer than K
    groups = np.array([0, 0, 1, 1, 2, 2])[labels]  # three scenes of two identities
    batches = _scene_batches(labels, groups, batch_size=8, k=4, rng=np.random.default_rng(0))
    assert len(batches) == 3
    for b in batches:
        ids, counts = np.unique(labels[b], return_counts=True)
        assert (counts == 4).all() and len(ids) == 2
        assert len(set(groups[b].tolist())) == 1  # both look-alikes of one scene together


def test_groups_sampler_with_both_losses_from_init(tmp_path: Path) -> None:
    torch.set_num_threads(1)
    x, y = _crops(n_ids=10, per_id=6)
    groups = y // 2  # five scenes of two identities
    frames = np.tile(np.arange(6) * 3, 10)
    start = AppearanceEncoder.new({"input_hw": list(HW)}, seed=3)
    start.save(tmp_path / "start.pt")
    cfg = TrainConfig(epochs=6, batch_size=16, lr=3e-3, loss="both", sampler="groups",
                      input_hw=HW, held_out=0.2, init=str(tmp_path / "start.pt"))
    _, metrics = train(x, y, cfg, groups=groups, frames=frames)
    assert metrics["loss_per_epoch"][-1] < metrics["loss_per_epoch"][0]
    # one whole scene is held out: each of its 12 crops queries its look-alike scene
    assert metrics["held_out_identities"] == 2
    assert metrics["reid_held_out"]["queries"] == 12
    with pytest.raises(InputError, match="sampler"):
        train(x, y, TrainConfig(sampler="pairs", input_hw=HW))
    wrong = TrainConfig(input_hw=(64, 32), init=str(tmp_path / "start.pt"))
    with pytest.raises(InputError, match="crops are"):
        train(x, y, wrong)


def test_evaluate_encoder_cli(tmp_path: Path, capsys) -> None:
    import json

    from perception.cli import main

    x, y = _crops(n_ids=4, per_id=4)
    for i, (img, lab) in enumerate(zip(x, y, strict=True)):
        folder = tmp_path / "crops" / f"ep{lab // 2:06d}-{lab}"
        folder.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(folder / f"{3 * (i % 4):03d}.png"), img[:, :, ::-1])
    out = tmp_path / "eval.json"
    assert main(["evaluate-encoder", "--crops", str(tmp_path / "crops"), "--encoder",
                 "histogram", "--encoder", "constant", "--json", str(out)]) == 0
    rows = {r["encoder"]: r for r in json.loads(out.read_text())["results"]}
    # two colour identities per scene: the histogram tells them apart, a constant cannot
    assert rows["histogram"]["scene"]["rank1"] == 1.0
    assert rows["histogram"]["scene"]["queries"] == 16
    assert rows["constant"]["scene"]["mAP"] < 0.9
    assert rows["histogram"]["ms_per_10_crops"] > 0
    (tmp_path / "crops" / "ep000000-0" / "boxes.txt").write_text("000.png 0 0 5\n")
    capsys.readouterr()
    assert main(["evaluate-encoder", "--crops", str(tmp_path / "crops")]) == 2
    assert "boxes.txt, line 1" in capsys.readouterr().err
    assert main(["evaluate-encoder", "--crops", str(tmp_path / "nope")]) == 2


def test_a_small_student_learns_its_teachers_descriptors(tmp_path: Path) -> None:
    torch.set_num_threads(1)
    x, y = _crops()
    teacher, _ = train(x, y, TrainConfig(epochs=6, batch_size=24, lr=3e-3, input_hw=HW,
                                         held_out=0.0))
    teacher.save(tmp_path / "teacher.pt")
    cfg = TrainConfig(epochs=30, batch_size=24, lr=3e-3, loss="distill", input_hw=HW,
                      held_out=0.0, teacher=str(tmp_path / "teacher.pt"), widths=(8, 16, 32),
                      stem_stride=2)
    untrained, _ = train(x, y, cfg, steps=1)
    student, metrics = train(x, y, cfg)
    losses = metrics["loss_per_epoch"]  # 1 - cosine to the teacher, per epoch
    assert losses[-1] < 0.5 * losses[0], losses
    target = teacher.embed(x)
    before = np.median(np.sum(untrained.embed(x) * target, axis=1))
    after = np.median(np.sum(student.embed(x) * target, axis=1))
    assert after > 0.6 and after > before + 0.3, (before, after)
    # the architecture travels with the weights; a file without stem_stride reads as 1
    student.save(tmp_path / "student.pt")
    again = AppearanceEncoder.from_weights(tmp_path / "student.pt")
    assert again.config["stem_stride"] == 2 and again.config["widths"] == [8, 16, 32]
    np.testing.assert_array_equal(again.embed(x[:3]), student.embed(x[:3]))
    assert "stem_stride" not in AppearanceEncoder.from_weights(
        Path(__file__).parents[3] / "assets" / "models" / "encoder.pt").config
    with pytest.raises(InputError, match="teacher"):
        train(x, y, TrainConfig(epochs=1, loss="distill", input_hw=HW))
