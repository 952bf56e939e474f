"""The lab's steps write only under the data folder and never overlap ``make models``;
every committed card follows the one template."""

from __future__ import annotations

from pathlib import Path

import pytest

from experiments.card import SECTIONS, card_sections, card_text
from experiments.lab import lab_steps, outside
from experiments.models import SHIPPED, steps

ROOT = Path(__file__).resolve().parents[2]


def test_lab_steps_write_under_data_and_apart_from_the_chain(tmp_path) -> None:
    data = tmp_path / "data"
    lab, chain = lab_steps(data), steps(data)
    assert not set(lab) & set(chain)
    assert {step for step, _ in SHIPPED.values()} <= set(chain)
    for name, cmd in lab.items():
        assert not outside(data, cmd), name
    assert outside(data, ["x", "--out", str(tmp_path / "assets")]) == [str(tmp_path / "assets")]


CARDS = sorted([*ROOT.glob("assets/models/*.md"), *ROOT.glob("assets/policies/*/README.md")])


@pytest.mark.parametrize("card", CARDS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_card_has_the_template_sections(card: Path) -> None:
    assert card_sections(card.read_text()) == list(SECTIONS)


def test_card_text_refuses_a_missing_section() -> None:
    with pytest.raises(ValueError, match="Limits"):
        card_text("x", {s: [] for s in SECTIONS if s != "Limits"})
