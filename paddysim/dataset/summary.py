"""The dataset-wide files, built at the end from the per-episode records
(``meta/episode-NNNNNN.json``) so they always agree with the per-image label files:
``coco.json`` and ``dataset.yaml``.
"""

from __future__ import annotations

import json
from pathlib import Path

import yaml

from paddysim.dataset import GENERATOR_VERSION, labels
from paddysim.dataset.imaging import IMAGE_RANGES
from paddysim.dataset.randomize import RANGES
from paddysim.util.fileio import write_json_atomic, write_text_atomic
from perception import CLASS_NAMES

TRAIN_SPLIT = 0.65  # the paper's 65/35 split; the trainer shuffles with ``seed``


def load_records(out: Path, episodes: int) -> list[dict]:
    """The records of episodes 0 .. episodes-1, in order (all must exist)."""
    from paddysim.dataset.episode import record_path

    return [json.loads(record_path(out, i).read_text()) for i in range(episodes)]


def images_of(records: list[dict]) -> list[dict]:
    """Every image entry of ``records`` in image-index order."""
    return [im for rec in records for im in rec["images"]]


def coco(records: list[dict]) -> dict:
    """COCO detection JSON: categories 1 person, 2 water_buffalo; ``bbox`` is
    ``[x, y, w, h]`` in pixels (top-left corner); ``file_name`` is relative to ``images/``.
    Each annotation also keeps ``visibility``, ``truncated`` and the simulator's
    ``actor_id`` (unique within an image's episode)."""
    images, annotations = [], []
    for image_id, im in enumerate(images_of(records), 1):
        images.append({"id": image_id, "file_name": Path(im["file"]).name,
                       "width": im["width"], "height": im["height"]})
        for lb in im["labels"]:
            w, h = lb["x2"] - lb["x1"], lb["y2"] - lb["y1"]
            annotations.append({
                "id": len(annotations) + 1, "image_id": image_id,
                "category_id": lb["class_id"] + 1, "bbox": [lb["x1"], lb["y1"], w, h],
                "area": w * h, "iscrowd": 0, "visibility": lb["visibility"],
                "truncated": int(lb["truncated"]), "actor_id": lb["actor_id"]})
    return {"info": {"description": "paddysim synthetic paddy-field obstacles",
                     "version": GENERATOR_VERSION},
            "licenses": [], "images": images, "annotations": annotations,
            "categories": [{"id": i + 1, "name": n, "supercategory": "obstacle"}
                           for i, n in enumerate(CLASS_NAMES)]}


def remake_command(settings: dict) -> str:
    """The command line that makes this dataset again (any ``--workers``)."""
    crops = " --crops" if settings["crops"] else ""
    crops += " --lookalikes" if settings.get("lookalikes") else ""
    return (f"paddysim dataset --images {settings['images']} --seed {settings['seed']} "
            f"--size {settings['width']}x{settings['height']} "
            f"--format {','.join(settings['formats'])}{crops} "
            f"--frames-per-episode {settings['frames_per_episode']} --out DIR")


def dataset_yaml(records: list[dict], settings: dict) -> str:
    """``dataset.yaml``: what ``perception.detector.datasets.read_dataset`` reads
    (``names``, ``split``, ``seed`` — the trainer's split seed, here the generation seed)
    plus how the data was made."""
    counts = {n: 0 for n in CLASS_NAMES}
    for im in images_of(records):
        for lb in im["labels"]:
            counts[CLASS_NAMES[lb["class_id"]]] += 1
    crops = {k: v for rec in records for k, v in rec.get("crops", {}).items()}
    meta = {
        "names": list(CLASS_NAMES),
        "nc": len(CLASS_NAMES),
        "split": TRAIN_SPLIT,
        "seed": settings["seed"],
        "split_note": "the trainer shuffles the images with 'seed' and trains on the first "
                      "'split' of them; frames of one episode are near-duplicates, so measure "
                      "held-out accuracy on a dataset generated with another --seed; "
                      "`perception train --split-block N` (N = frames per episode, which "
                      "are numbered consecutively) keeps each episode on one side",
        "images": len(images_of(records)),
        "objects": counts,
        "size": [settings["width"], settings["height"]],
        "formats": list(settings["formats"]),
        "layout": {"images": "images/<stem>.jpg",
                   "yolo": "labels/<stem>.txt" if "yolo" in settings["formats"] else None,
                   "voc": "voc/<stem>.xml" if "voc" in settings["formats"] else None,
                   "coco": "coco.json" if "coco" in settings["formats"] else None,
                   "crops": "crops/<identity>/<n>.jpg" if settings["crops"] else None},
        "crops": {"identities": len(crops), "images": sum(crops.values()),
                  "min_visibility": labels.CROP_MIN_VISIBILITY,
                  "min_height_px": labels.CROP_MIN_HEIGHT} if settings["crops"] else None,
        "label_filter": {"box": "visible box (whole pixels)",
                         "min_visibility": labels.MIN_VISIBILITY,
                         "min_height_px": labels.MIN_HEIGHT},
        "generator": {"version": GENERATOR_VERSION, "seed": settings["seed"],
                      "episodes": len(records),
                      "frames_per_episode": settings["frames_per_episode"],
                      "command": remake_command(settings)},
        "randomisation": {"scene": RANGES, "image": IMAGE_RANGES},
    }
    return yaml.safe_dump(meta, sort_keys=False, default_flow_style=None)


def write_summary(out: Path, records: list[dict], settings: dict) -> None:
    """Write ``coco.json`` (when asked for) and ``dataset.yaml`` atomically."""
    if "coco" in settings["formats"]:
        write_json_atomic(out / "coco.json", coco(records))
    write_text_atomic(out / "dataset.yaml", dataset_yaml(records, settings))
