"""The settings core: hand-computed edges, types, NaN, merging, the default table."""

from __future__ import annotations

import math

import pytest

from perception.build import default_config, merge_config
from perception.errors import InputError
from perception.settings import TRACKER, Group, Setting, defaults, lookup, validate
from perception.tracking.config import TrackerConfig

G = Group("g", "a test group", {
    "p": Setting("float", 0.5, "a probability", minimum=0.0, maximum=1.0),
    "q": Setting("float", 0.1, "open above", minimum=0.0, maximum=1.0, exclusive_maximum=True),
    "n": Setting("int", 3, "a count", minimum=1, maximum=10),
    "b": Setting("bool", False, "a flag"),
    "c": Setting("choice", "a", "a choice", choices=("a", "b"), prefixes=("python:",)),
    "o": Setting("int", None, "optional", minimum=0, nullable=True),
}, groups={"sub": Group("sub", "nested", {"x": Setting("float", 1.0, "x", minimum=0.0)})},
    options=True)


def test_defaults_and_merge() -> None:
    assert defaults(G) == {"p": 0.5, "q": 0.1, "n": 3, "b": False, "c": "a", "o": None,
                           "sub": {"x": 1.0}, "options": {}}
    out = validate(G, {"n": 10, "sub": {"x": 2}, "options": {"k": 1}}, "t")
    assert out["n"] == 10 and out["sub"] == {"x": 2} and out["options"] == {"k": 1}
    assert validate(G, {"p": 1}, "t")["p"] == 1  # an integer for a float is kept as given


@pytest.mark.parametrize("values", [{"p": 0.0}, {"p": 1.0}, {"n": 1}, {"n": 10},
                                    {"q": 0.999}, {"o": None}, {"o": 0}, {"c": "python:m:f"}])
def test_range_edges_are_accepted(values: dict) -> None:
    validate(G, values, "t")


@pytest.mark.parametrize("values, words", [
    ({"p": -1e-9}, ["g.p", "-1e-09", "0 <= x <= 1"]),
    ({"p": 1.0000001}, ["g.p", "1.0000001"]),
    ({"q": 1.0}, ["g.q", "0 <= x < 1"]),
    ({"n": 0}, ["g.n", "1 <= x <= 10"]),
    ({"n": 11}, ["g.n"]),
    ({"n": 2.5}, ["g.n", "an integer"]),
    ({"n": 3.0}, ["g.n", "3.0"]),  # a whole float is refused for an int
    ({"n": True}, ["g.n", "True"]),  # bool is not an int
    ({"n": "abc"}, ["g.n", "'abc'"]),
    ({"p": math.nan}, ["g.p", "nan", "finite"]),
    ({"p": math.inf}, ["g.p", "inf"]),
    ({"p": None}, ["g.p", "None"]),
    ({"b": 1}, ["g.b", "true | false"]),
    ({"c": "z"}, ["g.c", "'z'", "a | b"]),
    ({"o": -1}, ["g.o", "null"]),
    ({"zz": 1}, ["'zz'", "known: p, q, n"]),
    ({"sub": {"y": 1}}, ["'y'", "g.sub"]),
    ({"sub": 3}, ["g.sub", "mapping"]),
    ({"options": 3}, ["g.options", "mapping"]),
])
def test_one_past_the_edge_and_wrong_types_are_refused(values: dict, words: list[str]) -> None:
    with pytest.raises(InputError) as err:
        validate(G, values, "where.yaml")
    message = str(err.value)
    assert message.startswith("where.yaml: ") and "\n" not in message
    assert all(w in message for w in words), message


def test_lookup_and_perception_views() -> None:
    assert lookup(G, "sub.x").default == 1.0 and lookup(G, "options.any") is None
    with pytest.raises(InputError, match="unknown setting 'g.nope'"):
        lookup(Group("", "", groups={"g": G}), "g.nope")
    assert default_config()["tracker"]["min_confidence"] == 0.3
    assert default_config()["tracker"]["nn_budget"] == 100
    assert merge_config({"tracker": {"max_age": 15}})["tracker"]["max_age"] == 15


def test_one_source_of_tracker_defaults_and_the_reference_preset() -> None:
    cfg, ref = TrackerConfig(), TrackerConfig.reference()
    for name in ("min_confidence", "nn_budget", "max_age", "n_init", "max_iou_distance",
                 "max_cosine_distance", "nms_max_overlap", "min_detection_height"):
        assert getattr(cfg, name) == default_config()["tracker"][name] == \
            TRACKER.settings[name].default
    assert (ref.min_confidence, ref.nn_budget) == (0.8, None)
    with pytest.raises(InputError, match="max_age: 0"):
        TrackerConfig(max_age=0)
    # a per-kind range: sort and bytetrack allow max_age 0
    validate(TRACKER, {"kind": "sort", "max_age": 0}, "t")
    with pytest.raises(InputError, match="tracker.max_age: 0"):
        validate(TRACKER, {"kind": "deepsort", "max_age": 0}, "t")


def test_the_default_table() -> None:
    from perception.settings.render import as_text, rows

    table = rows(TRACKER)
    assert [r["name"] for r in table][:5] == ["kind", "min_confidence", "max_cosine_distance",
                                              "nn_budget", "max_age"]
    assert table[1] == {"name": "min_confidence", "default": 0.3, "allowed": "0 <= x <= 1",
                        "unit": "", "doc": "detections scoring below are dropped first"}
    assert table[3]["allowed"] == "1 <= x <= 100000 | null"
    assert "preset reference" in as_text({"tracker": (TRACKER, ())})
