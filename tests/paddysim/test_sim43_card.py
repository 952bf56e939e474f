"""The 4:3 stage's card writer ships its weights and keeps the earlier card once, however
often ``make models`` rewrites the cards."""

from __future__ import annotations

import json

import torch

from paddysim.sim43_card import MARKER, NOTES, write_43_card
from perception.detector import build_model
from perception.detector.weights import load_weights, save_weights


def _stage(data, out) -> None:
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
    (out / "yolov3-paddy-lite.md").write_text("# Model card: `yolov3-paddy-lite.pt`\n\nthe 416 card\n")


def test_the_card_ships_the_stage_and_keeps_the_earlier_card_once(tmp_path) -> None:
    data, out = tmp_path / "data", tmp_path / "out"
    out.mkdir()
    assert not write_43_card(data, out, {})  # the stage has not run: nothing written
    _stage(data, out)
    log = {"paddy-lite-43": {"command": "perception train --img-size 128x96"}}
    (out / NOTES).parent.mkdir()
    (out / NOTES).write_text("**A/B at one epoch.** measured beside the chain\n")
    assert write_43_card(data, out, log)
    assert write_43_card(data, out, log)  # rewriting does not nest the card
    text = (out / "yolov3-paddy-lite.md").read_text()
    assert text.count(MARKER.strip()) == 1 and text.count("the 416 card") == 1
    assert "input **128×96** px" in text and "| 2 | 1.00e-04 | 0.5000 | 0.820 |" in text
    assert "`perception train --img-size 128x96`" in text
    # the committed notes come before the earlier card
    assert text.index("**A/B at one epoch.**") < text.index(MARKER.strip())
    assert load_weights(out / "yolov3-paddy-lite.pt")[0].input_wh == (128, 96)
