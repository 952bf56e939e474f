"""The shipped detector's card writer fills the card template and copies no weights;
``ship`` is the one place a shipped file is written."""

from __future__ import annotations

import json

import torch

from experiments.card import SECTIONS, card_sections
from experiments.models import SHIPPED, ship
from experiments.sim43_card import NOTES, STAGES, write_43_card
from perception.detector import build_model
from perception.detector.weights import load_weights, save_weights


def _stage(data) -> None:
    stage = data / "yolov3-paddy-lite-43"
    stage.mkdir(parents=True)
    model = build_model("yolov3-paddy-lite", input_size=128, input_height=96)
    save_weights(model, stage / "best.pt", ["person", "water_buffalo"])
    (stage / "loss.png").write_bytes(b"\x89PNG fake")
    history = [{"epoch": e, "lr": 1e-4, "train_loss": 1.0 / e, "val_AP50": 0.8 + e / 100,
                "val_mIoU": 0.7, "val_mIoU_matched": 0.8, "seconds": 60.0 * e} for e in (1, 2)]
    torch.save({"history": history}, stage / "last.pt")
    (stage / "summary.json").write_text(json.dumps({
        "img_size": 128, "img_height": 96, "epochs_run": 2, "max_epochs": 2, "best_epoch": 2,
        "precision": "fp32", "best_val_metrics": {"AP50": 0.82, "mIoU": 0.7,
                                                  "mIoU_matched": 0.8}}))


def test_the_card_follows_the_template_and_ships_nothing(tmp_path) -> None:
    data, out = tmp_path / "data", tmp_path / "out"
    out.mkdir()
    assert not write_43_card(data, out, {})  # the stage has not run: nothing written
    assert not list(out.iterdir())
    _stage(data)
    log = {"paddy-lite-43": {"command": "perception train --img-size 128x96"}}
    assert write_43_card(data, out, log)
    text = (out / "yolov3-paddy-lite.md").read_text()
    assert card_sections(text) == list(SECTIONS)
    assert "input **128×96** px" in text and "| 2 | 1.00e-04 | 0.5000 | 0.820 |" in text
    assert "`perception train --img-size 128x96`" in text
    assert f"]({NOTES})" in text and f"]({STAGES})" in text
    assert sorted(p.name for p in out.iterdir()) == ["yolov3-paddy-lite.md"]


def test_ship_copies_what_the_table_names_once_its_step_has_run(tmp_path) -> None:
    data, out = tmp_path / "data", tmp_path / "out"
    out.mkdir()
    _stage(data)
    assert ship(data, out, {}) == []  # no step recorded: nothing ships
    assert ship(data, out, {"paddy-lite-43": {}}) == ["yolov3-paddy-lite.pt",
                                                       "yolov3-paddy-lite-loss.png"]
    assert load_weights(out / "yolov3-paddy-lite.pt")[0].input_wh == (128, 96)
    assert len({name for name in SHIPPED}) == len(SHIPPED)
