"""`paddysim dataset`: determinism, agreement with the simulator's ground truth, three
formats with the same boxes, resuming, the detector's reader, bad input."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import cv2
import numpy as np
import pytest

from paddysim import cli
from paddysim.dataset import labels
from paddysim.dataset.episode import Job, render_episode
from paddysim.dataset.randomize import plan_episode
from paddysim.sensors import groundtruth
from paddysim.world.world import World
from perception.appearance.encoder_train import load_crops
from perception.detector.datasets import (
    load_sample,
    read_dataset,
    read_voc_labels,
    read_yolo_labels,
    split_samples,
)

W, H = 320, 240
ARGS = ["--images", "6", "--size", f"{W}x{H}", "--frames-per-episode", "3", "--crops",
        "--seed", "0", "--quiet"]


def _files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file()}


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ds") / "data"
    assert cli.main(["dataset", "--out", str(out), *ARGS]) == 0
    return out


def test_layout_and_label_counts(dataset: Path) -> None:
    stems = [f"{i:06d}" for i in range(6)]
    for stem in stems:
        assert (dataset / "images" / f"{stem}.jpg").is_file()
        assert (dataset / "labels" / f"{stem}.txt").is_file()
        assert (dataset / "voc" / f"{stem}.xml").is_file()
    assert (dataset / "coco.json").is_file() and (dataset / "dataset.yaml").is_file()
    n_labels = sum(len((dataset / "labels" / f"{s}.txt").read_text().splitlines())
                   for s in stems)
    assert n_labels >= 3  # seed 0 puts farmers and a buffalo in view
    image = cv2.imread(str(dataset / "images" / "000000.jpg"))
    assert image.shape == (H, W, 3)


def test_same_seed_same_bytes_whatever_the_worker_count(dataset: Path, tmp_path: Path) -> None:
    again = tmp_path / "again"
    assert cli.main(["dataset", "--out", str(again), "--workers", "2", *ARGS]) == 0
    assert _files(again) == _files(dataset)


def test_labels_agree_with_the_simulator_ground_truth(dataset: Path) -> None:
    plan = plan_episode(0, 1, 3, W, H)
    with World(plan.scenario) as world:
        for _ in range(plan.warmup_steps):
            world.step()
        frame = world.render()  # episode 1, frame 0 = image 000003
        gts = groundtruth.compute(frame, world.actors, world.uid_to_actor)
    assert gts
    boxes = read_yolo_labels(dataset / "labels" / "000003.txt", W, H, 2)
    expected = [(g.class_id, *g.visible_box) for g in gts
                if g.visible_box is not None and g.visibility >= labels.MIN_VISIBILITY
                and g.visible_box[3] - g.visible_box[1] >= labels.MIN_HEIGHT]
    assert len(boxes) == len(expected)
    np.testing.assert_allclose(boxes, np.array(expected, np.float32).reshape(-1, 5), atol=1e-2)


def test_the_filter_drops_small_and_hidden_objects() -> None:
    def gt(box, visibility):
        return groundtruth.GroundTruth(1, 1, "person", box, box, visibility, 0.0, 100, 10.0,
                                       (0.0, 0.0), (0.0, 0.0), "stand")

    kept = labels.select([gt((10, 10, 20, 40), 0.9), gt((10, 10, 20, 19), 0.9),
                          gt((10, 10, 20, 40), 0.2), gt(None, 0.0)])
    assert [(lb.x1, lb.y1, lb.x2, lb.y2) for lb in kept] == [(10, 10, 20, 40)]


def test_the_three_formats_describe_the_same_boxes(dataset: Path) -> None:
    coco = json.loads((dataset / "coco.json").read_text())
    assert [c["name"] for c in coco["categories"]] == ["person", "water_buffalo"]
    assert [c["id"] for c in coco["categories"]] == [1, 2]
    for image in coco["images"]:
        stem = Path(image["file_name"]).stem
        yolo = read_yolo_labels(dataset / "labels" / f"{stem}.txt", W, H, 2)
        voc = read_voc_labels(dataset / "voc" / f"{stem}.xml", ("person", "water_buffalo"))
        anns = [a for a in coco["annotations"] if a["image_id"] == image["id"]]
        from_coco = np.array([[a["category_id"] - 1, a["bbox"][0], a["bbox"][1],
                               a["bbox"][0] + a["bbox"][2], a["bbox"][1] + a["bbox"][3]]
                              for a in anns], np.float32).reshape(-1, 5)
        np.testing.assert_allclose(yolo, voc, atol=1e-2)
        np.testing.assert_array_equal(voc, from_coco)
        root = ET.parse(dataset / "voc" / f"{stem}.xml").getroot()
        assert root.findtext("filename") == f"{stem}.jpg"
        assert root.findtext("size/width") == str(W) and root.findtext("size/height") == str(H)
        assert all(o.findtext("difficult") == "0" for o in root.iter("object"))


def test_a_killed_run_resumes_without_changing_anything(dataset: Path, tmp_path: Path) -> None:
    partial = tmp_path / "partial"
    shutil.copytree(dataset, partial)
    # as if killed during episode 1: no record, one image and label missing, no summary
    (partial / "meta" / "episode-000001.json").unlink()
    (partial / "images" / "000004.jpg").unlink()
    (partial / "labels" / "000005.txt").unlink()
    (partial / "coco.json").unlink()
    (partial / "dataset.yaml").unlink()
    before = (partial / "images" / "000000.jpg").stat().st_mtime_ns
    assert cli.main(["dataset", "--out", str(partial), *ARGS]) == 0
    assert _files(partial) == _files(dataset)
    assert (partial / "images" / "000000.jpg").stat().st_mtime_ns == before  # not redone


def test_the_detector_reader_and_the_encoder_loader_read_it(dataset: Path) -> None:
    spec = read_dataset(dataset)
    assert spec.names == ("person", "water_buffalo") and len(spec.samples) == 6
    assert all(s.label is not None and s.label.suffix == ".txt" for s in spec.samples)
    train, val = split_samples(spec)
    assert len(train) + len(val) == 6
    image, boxes = load_sample(spec.samples[0], spec.names)
    assert image.shape == (H, W, 3) and boxes.shape[1] == 5
    crops, ids, names = load_crops(dataset / "crops", (64, 32))
    assert len(names) >= 3 and len(crops) == len(ids) >= 3


def test_crops_are_the_visible_boxes(dataset: Path, tmp_path: Path) -> None:
    record = json.loads((dataset / "meta" / "episode-000000.json").read_text())
    for k, image in enumerate(record["images"]):
        for lb in image["labels"]:
            crop = dataset / "crops" / f"ep000000-{lb['actor_id']}" / f"{k:03d}.jpg"
            big = lb["visibility"] >= labels.CROP_MIN_VISIBILITY and \
                lb["y2"] - lb["y1"] >= labels.CROP_MIN_HEIGHT
            assert crop.is_file() == big
            if not big:
                continue
            # cut as the tracker cuts for the CNN: widened about the centre to 1:2, clipped
            # to the image; boxes.txt holds the object's box inside the crop
            h, w = cv2.imread(str(crop)).shape[:2]
            bw, bh = lb["x2"] - lb["x1"], lb["y2"] - lb["y1"]
            x1, y1 = lb["x1"], lb["y1"]
            boxes = dict(line.split(" ", 1) for line in
                         (crop.parent / "boxes.txt").read_text().splitlines())
            bx1, by1, bx2, by2 = (int(v) for v in boxes[crop.name].split())
            assert (bx2 - bx1, by2 - by1) == (bw, bh)
            assert w >= bw and h >= bh
            wide = max(bw, bh / 2)  # the 1:2 window before clipping
            unclipped = x1 - (wide - bw) / 2 >= 1 and lb["x2"] + (wide - bw) / 2 <= W - 1 \
                and y1 - (2 * wide - bh) / 2 >= 1 and lb["y2"] + (2 * wide - bh) / 2 <= H - 1
            if unclipped:
                assert abs(h - 2 * w) <= 2


def test_render_episode_writes_only_the_formats_asked_for(tmp_path: Path) -> None:
    render_episode(Job(0, 0, 0, 1, 96, 64, 6, ("voc",), False), tmp_path)
    assert (tmp_path / "voc" / "000000.xml").is_file()
    assert not (tmp_path / "labels").exists() and not (tmp_path / "crops").exists()


@pytest.mark.parametrize("flags", [
    ["--images", "0"], ["--images", "3", "--size", "12x"], ["--images", "3", "--size", "8x8"],
    ["--images", "3", "--format", "yolo,kitti"], ["--images", "3", "--workers", "0"],
    ["--images", "3", "--seed", "-1"], ["--images", "3", "--frames-per-episode", "0"],
    ["--images", "many"],
])
def test_bad_flags_exit_2(flags: list[str], tmp_path: Path, capsys) -> None:
    try:
        code = cli.main(["dataset", "--out", str(tmp_path / "o"), *flags])
    except SystemExit as exc:  # argparse's own type errors
        code = exc.code
    assert code == 2
    assert "Traceback" not in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_bad_output_folders_exit_2(dataset: Path, tmp_path: Path) -> None:
    a_file = tmp_path / "file"
    a_file.write_text("x")
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    for out in (a_file, foreign):
        assert cli.main(["dataset", "--out", str(out), "--images", "2", "--quiet"]) == 2
    assert (foreign / "notes.txt").read_text() == "mine" and len(list(foreign.iterdir())) == 1
    other = [*ARGS]
    other[other.index("--seed") + 1] = "5"  # resuming with other settings is refused
    assert cli.main(["dataset", "--out", str(dataset), *other]) == 2


def test_lookalike_episodes_dress_each_class_alike() -> None:
    plain = plan_episode(7, 3, 4, 320, 240)
    alike = plan_episode(7, 3, 4, 320, 240, lookalikes=True)
    actors = alike.scenario.data["actors"]
    assert 3 <= len(actors) <= 5
    farmers = [a for a in actors if a["kind"] == "farmer"]
    buffaloes = [a for a in actors if a["kind"] == "buffalo"]
    for group, keys in ((farmers, ("shirt", "trousers", "skin")), (buffaloes, ("hide",))):
        for key in keys:
            assert len({tuple(a["looks"][key]) for a in group}) <= 1
    assert len({a["hat"] for a in farmers}) <= 1
    # member colour gains stay within ±3 % of one another's group gain (ratio ≤ 1.03/0.97)
    for group in (farmers, buffaloes):
        gains = np.array([alike.colour_gain[a["id"]] for a in group])
        if len(gains) > 1:
            assert (gains.max(0) / gains.min(0)).max() <= 1.03 / 0.97 + 1e-3
    # the plain episode has no looks keys and draws as before the option existed
    assert all(a["looks"] is None for a in plain.scenario.data["actors"])
    assert plain.scenario.data["camera"] == alike.scenario.data["camera"]
