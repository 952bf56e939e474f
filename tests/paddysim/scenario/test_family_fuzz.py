"""Bad family files through ``paddysim run scenario FILE``: each is refused with exit 2, one
paragraph naming the file, the line and the field, no traceback, nothing written, before
any world is built. (The corpus of the family keys; the plain scenario keys' corpus is in
tests/paddysim/test_readers_fuzz.py.)"""

from __future__ import annotations

import pytest
from cli_checks import refused, scenario_file_refused

from paddysim.cli import main


def _actor(start: str = "[1, 2]", extra: str = "") -> str:
    return f"actors:\n  - kind: farmer\n    start: {start}\n{extra}"


F = "actors[0].start[0]"
# case → (file text, words the message must hold: line, field, what is wrong)
CASES: dict[str, tuple[str, list[str]]] = {
    "uniform-three": (_actor("[{uniform: [1, 2, 3]}, 0]"),
                      ["line 3", F + ".uniform", "expected [low, high]"]),
    "uniform-reversed": (_actor("[{uniform: [5, 1]}, 0]"), ["line 3", "low <= high"]),
    "uniform-string": (_actor("[{uniform: [a, 1]}, 0]"),
                       [F + ".uniform[0]", "low: expected a finite number"]),
    "uniform-nan": (_actor("[{uniform: [.nan, 1]}, 0]"), [F + ".uniform[0]", "finite"]),
    "normal-negative-sigma": (_actor("[{normal: [0, -1]}, 0]"),
                              [F + ".normal[1]", "sigma must be 0 or more"]),
    "normal-not-list": (_actor("[{normal: 3}, 0]"), [F + ".normal", "[mean, sigma]"]),
    "choice-empty": (_actor("[{choice: []}, 0]"), [F + ".choice", "non-empty list"]),
    "weights-length": (_actor("[{choice: [1, 2], weights: [1]}, 0]"),
                       [F + ".weights", "2 finite numbers"]),
    "weights-negative": (_actor("[{choice: [1, 2], weights: [1, -1]}, 0]"),
                         [F + ".weights", "0 or more"]),
    "weights-zero": (_actor("[{choice: [1, 2], weights: [0, 0]}, 0]"),
                     [F + ".weights", "sum to 0"]),
    "weights-nan": (_actor("[{choice: [1, 2], weights: [.nan, 1]}, 0]"), [F + ".weights"]),
    "weights-without-choice": (_actor("[{uniform: [0, 1], weights: [1]}, 0]"),
                               [F + ".weights", "unknown key 'weights' beside uniform"]),
    "unknown-beside": (_actor("[{uniform: [0, 1], scale: 2}, 0]"),
                       [F + ".scale", "unknown key 'scale'"]),
    "two-distributions": (_actor("[{uniform: [0, 1], normal: [0, 1]}, 0]"),
                          [F, "one of uniform"]),
    "modifier-only": (_actor("[{times: 2}, 0]"), [F, "times without a distribution"]),
    "times-string": (_actor("[{uniform: [0, 1], times: two}, 0]"),
                     [F + ".times", "expected a finite number or a distribution"]),
    "times-on-text": ("description: {choice: [a, b], times: 2}\n",
                      ["line 1", "field description", "times acts on a number"]),
    "var-unknown": (_actor("[{var: x}, 0]"), [F + ".var", "no variable 'x'"]),
    "var-before-declared": ("vary:\n  a: {var: b}\n  b: 1\n", ["line 2", "vary.a.var",
                                                                "no variable 'b'"]),
    "vary-not-mapping": ("vary: [1, 2]\n", ["line 1", "field vary", "expected a mapping"]),
    "vary-bad-name": ("vary:\n  1x: 3\n", ["line 2", "vary.1x", "variable name"]),
    "side-string": (_actor("[{side: left}, 0]"), [F + ".side", "expected a finite number"]),
    "template-unknown": (_actor() + "  - {template: nope}\n",
                         ["line 4", "actors[1].template", "no template 'nope'"]),
    "template-cycle": ("family:\n  templates:\n    a: {template: b}\n    b: {template: a}\n",
                       ["line 3", "family.templates.a", "names itself"]),
    "template-not-name": (_actor() + "  - {template: [a]}\n",
                          ["actors[1].template", "no template"]),
    "repeat-negative": ("actors: {repeat: -1, each: {kind: farmer, start: [1, 2]}}\n",
                        ["line 1", "actors.repeat", "count 0..1000"]),
    "repeat-too-many": ("actors: {repeat: 100000, each: {kind: farmer, start: [1, 2]}}\n",
                        ["actors.repeat", "count 0..1000"]),
    "repeat-fraction": ("actors: {repeat: 1.5, each: {kind: farmer, start: [1, 2]}}\n",
                        ["actors.repeat", "count"]),
    "repeat-without-each": ("actors: {repeat: 2}\n", ["field actors", "repeat needs each"]),
    "repeat-bomb": ("tags: {repeat: 1000, each: {repeat: 1000, each: a}}\n",
                    ["field tags", "more than 100000 values"]),
    "family-unknown-key": ("family:\n  split: {a: [0]}\n", ["line 2", "family.split",
                                                             "unknown key 'split'"]),
    "family-not-mapping": ("family: 3\n", ["field family", "expected a mapping"]),
    "splits-without-modulo": ("family:\n  splits: {a: [0]}\n",
                              ["field family.modulo", "splits need modulo"]),
    "modulo-without-splits": ("family:\n  modulo: 5\n", ["family.modulo", "without splits"]),
    "modulo-zero": ("family:\n  modulo: 0\n  splits: {a: [0]}\n", ["line 2", "family.modulo"]),
    "split-remainder-range": ("family:\n  modulo: 5\n  splits: {a: [5]}\n",
                              ["family.splits.a", "remainders 0..4"]),
    "split-overlap": ("family:\n  modulo: 5\n  splits: {a: [0, 1], b: [1]}\n",
                      ["family.splits.b", "remainder 1 is listed twice"]),
    "split-empty": ("family:\n  modulo: 5\n  splits: {a: []}\n", ["family.splits.a"]),
    "split-bad-name": ("family:\n  modulo: 5\n  splits: {a-b: [0]}\n",
                       ["family.splits.a-b", "split name"]),
    "seed-distribution": ("seed: {uniform: [0, 9]}\nvary: {}\n",
                          ["line 1", "field seed", "expected an integer 0 or more"]),
    "member-out-of-range": (_actor(extra="    script:\n      - walk_to: [1, 1]\n"
                                   "        speed: {uniform: [5, 6]}\n"),
                            ["line 6", "actors[0].script[0].speed", "above the maximum",
                             "member 0 of family"]),
    "member-bad-posture": ("actors:\n  - kind: buffalo\n    start: [1, 2]\n"
                           "    posture: {choice: [squat]}\n",
                           ["line 4", "actors[0].posture", "not a buffalo posture"]),
    "member-unknown-key": (_actor(extra="    colour: {choice: [red]}\n"),
                           ["line 4", "actors[0].colour", "unknown key"]),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_family_files_are_refused(tmp_path, capsys, warm, case):
    text, words = CASES[case]
    err = scenario_file_refused(main, capsys, tmp_path, case, text, *words)
    assert len(err.strip().splitlines()) == 1  # one paragraph


def test_a_bad_member_fails_where_scenarios_show_draws_it(tmp_path, capsys):
    """Member 0 is fine; a later member draws a speed out of range: --show names it."""
    path = tmp_path / "late.yaml"
    path.write_text(_actor(extra="    script:\n      - walk_to: [1, 1]\n"
                           "        speed: {choice: [1.0, 9.0], weights: [0.5, 0.5]}\n"))
    code = main(["scenarios", "--family", str(path), "--show", "50"])
    refused(capsys, code, "late.yaml, line 6", "actors[0].script[0].speed",
            "above the maximum", "of family late")
