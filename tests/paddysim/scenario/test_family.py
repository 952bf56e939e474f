"""Scenario families: each distribution draws what its rule says from
``default_rng(seed)`` in document order; members validate with the scenario schema; the
seed picks the member (loader, overrides, ``paddysim scenarios --family``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from paddysim.cli import main as cli_main
from paddysim.scenario import available, load_scenario
from paddysim.scenario.family import Family, is_family
from paddysim.scenario.loader import families, load_family
from perception.errors import InputError
from perception.yamlio import parse_yaml


def _family(text: str, name: str = "fam") -> Family:
    raw, lines = parse_yaml(text, f"{name}.yaml")
    return Family.from_document(raw, lines, f"{name}.yaml", name)


ONE = "actors:\n  - kind: farmer\n    start: [{a}, {b}]\n"


def test_uniform_and_normal_draw_in_document_order():
    fam = _family(ONE.format(a="{uniform: [2, 5]}", b="{normal: [1, 0.5]}"))
    for seed in (0, 7, 123):
        r = np.random.default_rng(seed)
        x, y = r.uniform(2, 5), r.normal(1, 0.5)
        assert fam.resolve(seed)["actors"][0]["start"] == [x, y]
        assert fam.resolve(seed)["seed"] == seed


def test_choice_picks_by_cumulative_weight_of_one_random_draw():
    fam = _family("description: {choice: [a, b, c], weights: [1, 3, 0]}\n")
    for seed in range(40):
        u = np.random.default_rng(seed).random()
        assert fam.resolve(seed)["description"] == ("a" if u < 0.25 else "b")  # never c
    even = _family("description: {choice: [a, b]}\n")
    for seed in range(20):
        u = np.random.default_rng(seed).random()
        assert even.resolve(seed)["description"] == ("a" if u < 0.5 else "b")


def test_side_draws_the_sign_first_and_variables_are_shared():
    text = ("actors:\n  - vary: {s: {side: 1}}\n    kind: farmer\n"
            "    start: [{side: {uniform: [3, 4]}}, {uniform: [1, 2], times: {var: s}}]\n"
            "    heading: {var: s, times: -90, plus: 10}\n")
    fam = _family(text)
    for seed in range(10):
        r = np.random.default_rng(seed)
        s = 1.0 if r.random() < 0.5 else -1.0  # the actor's vary comes first
        sign = 1.0 if r.random() < 0.5 else -1.0
        x = sign * r.uniform(3, 4)
        y = r.uniform(1, 2) * s
        actor = fam.resolve(seed)["actors"][0]
        assert actor["start"] == [x, y] and actor["heading"] == s * -90 + 10


def test_parameters_may_be_variables_and_top_level_variables_reach_templates():
    text = ("vary: {lane: {uniform: [-1, 1]}}\n"
            "family:\n  templates:\n    walker:\n      kind: farmer\n"
            "      start: [5, {var: lane}]\n"
            "      script: [{walk_to: [0, {normal: [{var: lane}, 0.2]}]}]\n"
            "actors:\n  - {template: walker}\n  - {repeat: 2, each: {template: walker}}\n")
    fam = _family(text)
    r = np.random.default_rng(4)
    lane = r.uniform(-1, 1)
    ys = [r.normal(lane, 0.2) for _ in range(3)]
    actors = fam.resolve(4)["actors"]
    assert [a["id"] for a in actors] == [1, 2, 3]  # the repeat's items spliced in
    assert all(a["start"] == [5.0, lane] for a in actors)
    assert [a["script"][0]["walk_to"][1] for a in actors] == ys


def test_repeat_with_a_drawn_count_and_template_choice():
    text = ("family:\n  templates:\n    f: {kind: farmer, start: [1, 0]}\n"
            "    b: {kind: buffalo, start: [2, 0]}\n"
            "actors:\n  repeat: {choice: [0, 1, 2]}\n"
            "  each: {template: {choice: [f, b], weights: [0.7, 0.3]}}\n")
    fam = _family(text)
    for seed in range(15):
        r = np.random.default_rng(seed)
        u = r.random()
        n = sum(u >= c for c in (1 / 3, 2 / 3))  # equal weights: thirds
        kinds = ["farmer" if r.random() < 0.7 else "buffalo" for _ in range(n)]
        assert [a["kind"] for a in fam.resolve(seed)["actors"]] == kinds


def test_same_seed_same_member_and_plain_files_are_not_families():
    fam = load_family("encounters")
    assert fam.resolve(11) == fam.resolve(11)
    assert fam.resolve(11) != fam.resolve(12)
    for name in available():
        raw, _ = parse_yaml(Path(available()[name]).read_text(), name)
        assert not is_family(raw), name
    assert "encounters" in families() and "encounters" not in available()
    assert not set(families()) & set(available())


def test_seed_override_picks_the_member_and_keeps_other_overrides():
    base = load_scenario("encounters")
    fam = base.family
    assert base.data == fam.resolve(fam.default_seed)
    sc = base.with_overrides(duration=5.0, reflections=False).with_overrides(seed=4)
    want = fam.resolve(4)
    assert sc.data["actors"] == want["actors"] and sc.seed == 4
    assert sc.duration == 5.0 and sc.data["field"]["reflections"] is False
    assert sc.with_overrides(size=(320, 240)).data["actors"] == want["actors"]


def test_a_member_outside_a_field_range_names_the_source_line_and_member():
    text = ("actors:\n  - kind: farmer\n    start: [1, 2]\n    script:\n"
            "      - walk_to: [3, 4]\n        speed: {uniform: [0.01, 0.02]}\n")
    fam = _family(text, "slow")
    with pytest.raises(InputError) as err:
        fam.resolve(3)
    msg = str(err.value)
    assert "slow.yaml, line 6, field actors[0].script[0].speed" in msg
    assert "below the minimum" in msg and "member 3 of family slow" in msg


def test_split_seed_maps_into_the_split_within_its_block():
    fam = _family("family:\n  modulo: 4\n  splits: {a: [1, 3], b: [0]}\n")
    assert [fam.split_seed(s, "a") for s in range(8)] == [1, 1, 3, 3, 5, 5, 7, 7]
    assert [fam.split_seed(s, "b") for s in range(8)] == [0, 0, 0, 0, 4, 4, 4, 4]
    assert fam.members(2, 3, "a") == [3, 5, 7] and fam.members(2, 2) == [2, 3]
    assert fam.split_of(6) is None and fam.split_of(5) == "a"
    with pytest.raises(InputError, match="no split 'c'; its splits are a, b"):
        fam.split_seed(1, "c")


def test_scenarios_lists_families_and_shows_members(capsys):
    assert cli_main(["scenarios"]) == 0
    out = capsys.readouterr().out
    line = next(row for row in out.splitlines() if row.startswith("encounters "))
    assert "[family; splits train, heldout]" in line
    assert cli_main(["scenarios", "--family", "encounters", "--show", "5"]) == 0
    out = capsys.readouterr().out
    seeds = [row.split(":")[0] for row in out.splitlines() if row.startswith("seed ")]
    assert seeds == ["seed 0 (heldout)", "seed 1 (train)", "seed 2 (train)", "seed 3 (train)",
                     "seed 4 (train)"]
    first = load_family("encounters").resolve(0)["actors"][0]
    assert f"#1 {first['kind']} at ({first['start'][0]:.2f}" in out
    assert cli_main(["scenarios", "--family", "encounters", "--show", "3", "--seed", "7",
                     "--split", "heldout"]) == 0
    out = capsys.readouterr().out
    assert [row.split(" (")[0] for row in out.splitlines() if row.startswith("seed ")] == \
        ["seed 10", "seed 15", "seed 20"]


@pytest.mark.parametrize("argv, words", [
    (["scenarios", "--show", "5"], "--show needs --family"),
    (["scenarios", "--family", "crossing_farmer"], "not a scenario family"),
    (["scenarios", "--family", "encounters", "--split", "test"], "no split 'test'"),
    (["scenarios", "--family", "nope"], "unknown scenario 'nope'"),
])
def test_scenarios_bad_flags_exit_2(capsys, argv, words):
    assert cli_main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err


@pytest.mark.slow
def test_run_scenario_family_seed_picks_the_member(tmp_path):
    import yaml

    out = tmp_path / "run"
    assert cli_main(["run", "scenario", "encounters", "--seed", "4", "--frames", "2",
                     "--no-video", "--no-overlap", "--detector", "oracle", "--out", str(out),
                     "--quiet"]) == 0
    recorded = yaml.safe_load((out / "scenario.yaml").read_text())
    assert recorded["seed"] == 4 and recorded["name"] == "encounters"
    assert recorded["actors"] == load_family("encounters").resolve(4)["actors"]
    # the resolved member is a plain scenario: it loads back as one
    assert load_scenario(str(out / "scenario.yaml")).family is None


def test_the_docs_examples_are_families_that_draw():
    import re

    text = (Path(__file__).resolve().parents[3] / "docs" / "scenario_families.md").read_text()
    blocks = re.findall(r"```yaml\n(.*?)```", text, re.S)
    assert len(blocks) == 2
    for i, block in enumerate(blocks):
        fam = _family(block, f"doc{i}")
        members = [fam.resolve(s) for s in range(30)]
        assert all(m["actors"] for m in members)
    when = [m["actors"][0]["script"][0]["when"]["distance_to_machine"]["lt"]
            for m in (_family(blocks[0]).resolve(s) for s in range(10))]
    assert len(set(when)) == 10 and all(4.0 <= w < 8.0 for w in when)
    assert {_family(blocks[1]).resolve(s)["seed"] for s in range(3)} == {0, 1, 2}


def test_no_scenario_key_reads_as_a_distribution():
    """A plain scenario never resolves as a family: no schema key is a family key."""
    from paddysim.scenario import schema
    from paddysim.scenario.family import BASES, MODIFIERS

    reserved = set(BASES) | set(MODIFIERS) | {"vary", "family"}
    todo, keys = [schema.SCHEMA], set()
    while todo:
        table = todo.pop()
        for key, spec in table.items():
            keys.add(key)
            kind = spec.kind
            if isinstance(kind, tuple) and kind[0] == "list":
                kind = kind[1]
            if isinstance(kind, dict):
                todo.append(kind)
    assert "walk_to" in keys and not keys & reserved
