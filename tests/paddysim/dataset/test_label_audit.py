"""`paddysim label-audit`: the core and opened boxes of hand-made masks, agreement of its
labels with `paddysim dataset`'s for the same seed, and bad flags."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from paddysim import cli
from paddysim.dataset.audit import audit_rows, core_boxes, summarise
from paddysim.dataset.generate import Settings
from perception import CLASS_NAMES


def test_core_drops_small_fragments_and_opened_drops_thin_parts() -> None:
    mask = np.zeros((60, 80), bool)
    mask[10:40, 20:30] = True      # the body: 300 px, x 20-30, y 10-40
    mask[50:52, 70:72] = True      # a detached 4-px fragment (< 10 % of the body)
    mask[10, 30:45] = True         # a 1-px-thin tool handle, attached to the body
    core, opened = core_boxes(mask)
    assert core == (20, 10, 45, 40)    # the fragment is gone; the handle is attached
    assert opened == (20, 10, 30, 40)  # the handle is thinner than 3 px
    big = np.zeros((60, 80), bool)
    big[10:40, 20:30] = True
    big[10:40, 40:46] = True       # a second part of 180 px (a body split by a seedling row)
    assert core_boxes(big)[0] == (20, 10, 46, 40)


def test_its_labels_are_the_datasets(tmp_path: Path) -> None:
    """The audit renders the images `paddysim dataset` renders: same labels, same order."""
    args = ["--images", "4", "--seed", "7", "--frames-per-episode", "2"]
    assert cli.main(["dataset", "--out", str(tmp_path / "ds"), *args, "--quiet"]) == 0
    rows = audit_rows(Settings(images=4, seed=7, frames_per_episode=2).jobs())
    labels = []
    for meta in sorted((tmp_path / "ds" / "meta").glob("episode-*.json")):
        for image in json.loads(meta.read_text())["images"]:
            labels += [[lb["x1"], lb["y1"], lb["x2"], lb["y2"]] for lb in image["labels"]]
    assert labels and [r["label_box"] for r in rows] == labels
    for r in rows:  # the core box lies inside the label, and the opened one inside the core
        (lx1, ly1, lx2, ly2), (cx1, cy1, cx2, cy2) = r["label_box"], r["core_box"]
        ox1, oy1, ox2, oy2 = r["opened_box"]
        assert lx1 <= cx1 <= ox1 < ox2 <= cx2 <= lx2 and ly1 <= cy1 <= oy1 < oy2 <= cy2 <= ly2
        assert 0.0 < r["iou_label_opened"] <= r["iou_label_core"] <= 1.0
    summary = summarise(rows, CLASS_NAMES)
    assert summary["all"]["n"] == len(rows) and "det_label" not in summary["all"]


@pytest.mark.parametrize("flags, words", [
    (["--images", "0"], "argument --images: expected a positive number, got '0'"),
    (["--conf", "1.5"], "argument --conf: expected a number >= 0 and <= 1, got '1.5'"),
    (["--weights", "nope.pt"], "--weights nope.pt: no such file"),
])
def test_bad_flags_exit_2(flags: list[str], words: str, capsys) -> None:
    assert cli.main(["label-audit", *flags]) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err
