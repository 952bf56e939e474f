"""Script steps that start ``when:`` a condition holds: every field is checked by the
schema (file, line, field; exit 2 through ``paddysim run scenario``), and the motion runner
waits, then starts, as the condition says."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from paddysim.cli import main as paddysim_main
from paddysim.scenario import load_scenario
from paddysim.world import triggers
from paddysim.world.motion import Motion
from perception.errors import InputError

# line 6 holds the first actor's first step's `when`, line 12 the second actor's
TEMPLATE = """actors:
  - kind: farmer
    start: [10, -4]
    script:
      - walk_to: [10, 4]
        when: {first}
      - pause: 1.0
  - kind: farmer
    start: [12, -4]
    script:
      - walk_to: [12, 4]
        when: {second}
"""

# (first actor's when, second actor's when, line, field, words in the message)
W = "actors[0].script[0].when"
BAD = [
    ("{distance: {lt: 6}}", "{time: {gt: 0}}", 6, W + ".distance", "unknown key 'distance'"),
    ("{distance_to_machine: 6}", "{time: {gt: 0}}", 6, W + ".distance_to_machine",
     "expected a mapping"),
    ("{distance_to_machine: {lt: six}}", "{time: {gt: 0}}", 6,
     W + ".distance_to_machine.lt", "expected a number"),
    ("{distance_to_machine: {lt: .nan}}", "{time: {gt: 0}}", 6,
     W + ".distance_to_machine.lt", "finite"),
    ("{distance_to_machine: {lt: .inf}}", "{time: {gt: 0}}", 6,
     W + ".distance_to_machine.lt", "finite"),
    ("{distance_to_machine: {lt: -1}}", "{time: {gt: 0}}", 6,
     W + ".distance_to_machine.lt", "below the minimum"),
    ("{distance_to_machine: {lt: true}}", "{time: {gt: 0}}", 6,
     W + ".distance_to_machine.lt", "expected a number"),
    ("{distance_to_machine: {eq: 6}}", "{time: {gt: 0}}", 6,
     W + ".distance_to_machine.eq", "unknown key 'eq'"),
    ("{distance_to_machine: {}}", "{time: {gt: 0}}", 6, W + ".distance_to_machine", "empty"),
    ("{distance_to_machine: {gt: 6, lt: 2}}", "{time: {gt: 0}}", 6,
     W + ".distance_to_machine", "never both hold"),
    ("{time: {gt: 3, lt: 3}}", "{time: {gt: 0}}", 6, W + ".time", "never both hold"),
    ("{time: {gt: -2}}", "{time: {gt: 0}}", 6, W + ".time.gt", "below the minimum"),
    ("{time_to_collision: soon}", "{time: {gt: 0}}", 6, W + ".time_to_collision",
     "expected a mapping"),
    ("{time_to_collision: {le: -0.5}}", "{time: {gt: 0}}", 6, W + ".time_to_collision.le",
     "below the minimum"),
    ("{}", "{time: {gt: 0}}", 6, W, "empty; give at least one of distance_to_machine"),
    ("", "{time: {gt: 0}}", 6, W, "empty"),  # `when:` with nothing after it (null)
    ("[distance_to_machine]", "{time: {gt: 0}}", 6, W, "expected a mapping"),
    ("{after: {actor: 9, step: 1}}", "{time: {gt: 0}}", 6, W + ".after.actor",
     "no actor with id 9"),
    ("{after: {actor: 2, step: 2}}", "{time: {gt: 0}}", 6, W + ".after.step",
     "out of range: actor 2 has 1 script step"),
    ("{after: {actor: 2, step: 0}}", "{time: {gt: 0}}", 6, W + ".after.step",
     "below the minimum 1"),
    ("{after: {actor: 2, step: 1.5}}", "{time: {gt: 0}}", 6, W + ".after.step",
     "expected an integer"),
    ("{after: {actor: true, step: 1}}", "{time: {gt: 0}}", 6, W + ".after.actor",
     "expected an integer"),
    ("{after: {actor: 2}}", "{time: {gt: 0}}", 6, W + ".after", "missing required key 'step'"),
    ("{after: {actor: 2, step: 1, when: 3}}", "{time: {gt: 0}}", 6, W + ".after.when",
     "unknown key"),
    ("{after: {actor: 1, step: 1}}", "{time: {gt: 0}}", 6, W + ".after", "never start"),
    ("{after: {actor: 2, step: 1}}", "{after: {actor: 1, step: 2}}", 6, W + ".after",
     "never start"),
    ("{machine_passes: {along: 3, point: [4, 0]}}", "{time: {gt: 0}}", 6,
     W + ".machine_passes", "not both"),
    ("{machine_passes: {}}", "{time: {gt: 0}}", 6, W + ".machine_passes", "empty"),
    ("{machine_passes: {along: -3}}", "{time: {gt: 0}}", 6, W + ".machine_passes.along",
     "below the minimum"),
    ("{machine_passes: {point: [4]}}", "{time: {gt: 0}}", 6, W + ".machine_passes.point",
     "2 numbers"),
    ("{machine_passes: {along: .nan}}", "{time: {gt: 0}}", 6, W + ".machine_passes.along",
     "finite"),
    ("{time: {gt: 0}}", "{time: {gt: 0}, speed: 1}", 12, "actors[1].script[0].when.speed",
     "unknown key 'speed'"),
]


def _write(tmp_path: Path, first: str, second: str) -> Path:
    path = tmp_path / "triggers.yaml"
    path.write_text(TEMPLATE.format(first=first, second=second))
    return path


@pytest.mark.parametrize("first, second, line, field, words", BAD)
def test_bad_when_names_file_line_and_field(tmp_path, first, second, line, field, words):
    path = _write(tmp_path, first, second)
    with pytest.raises(InputError) as err:
        load_scenario(str(path))
    message = str(err.value)
    assert str(path) in message and f"line {line}" in message, message
    assert f"field {field}:" in message, message
    assert words in message, message
    assert "\n" not in message


def test_when_alone_is_not_a_step(tmp_path):
    path = tmp_path / "alone.yaml"
    path.write_text("actors:\n  - kind: farmer\n    start: [1, 2]\n    script:\n"
                    "      - when: {time: {gt: 1}}\n")
    with pytest.raises(InputError, match="exactly one of"):
        load_scenario(str(path))


@pytest.mark.parametrize("first, second, line, field, words", BAD[::4])
def test_cli_exits_2_before_any_world(tmp_path, capsys, first, second, line, field, words):
    path = _write(tmp_path, first, second)
    out = tmp_path / "run"
    assert paddysim_main(["run", "scenario", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and field in err and f"line {line}" in err, err
    assert not out.exists()


def test_good_when_validates_and_absent_when_leaves_no_key(tmp_path):
    path = _write(tmp_path, "{distance_to_machine: {lt: 6, ge: 0.5}, time: {gt: 1}}",
                  "{after: {actor: 1, step: 2}, machine_passes: {point: [8, 0]}}")
    sc = load_scenario(str(path))
    first, second = sc.data["actors"][0]["script"], sc.data["actors"][1]["script"]
    assert first[0]["when"] == {"distance_to_machine": {"lt": 6.0, "ge": 0.5},
                                "time": {"gt": 1.0}}
    assert second[0]["when"]["after"] == {"actor": 1, "step": 2}
    assert "when" not in first[1]  # a step without `when` resolves as it always did
    assert "when:" not in load_scenario("crossing_farmer").to_yaml()
    again = tmp_path / "again.yaml"
    again.write_text(sc.to_yaml())  # a resolved scenario.yaml loads back to the same data
    assert load_scenario(str(again)).data == sc.data


# --- the motion runner ------------------------------------------------------------------

def _context(t=0.0, machine_x=0.0, vx=0.0, along=0.0, finished=None):
    return triggers.TriggerContext(t, machine_x, 0.0, 0.0, vx, 0.0, along,
                                   finished or (lambda actor_id: 0))


def _motion(when: dict, posture="squat") -> Motion:
    cond = triggers.condition(when, lambda point: float(point[0]))
    steps = [("hold", posture, 0.0), ("when", cond), ("walk_to", np.array([10.0, 5.0]), 1.0)]
    return Motion(10.0, 0.0, 0.0, steps, np.random.default_rng(0), posture="stand")


def test_waiting_actor_holds_the_posture_and_place_the_step_before_left():
    m = _motion({"time": {"ge": 1.0}})
    for k in range(1, 80):
        m.step(0.02, lambda i: None, _context(t=0.02 * k))
        if 0.02 * k < 1.0 - 1e-9:
            assert (m.x, m.y, m.posture, m.speed) == (10.0, 0.0, "squat", 0.0)
    assert m.y > 0.0 and m.posture == "walk"
    assert m.script_done == 1  # the hold; the `when` is not a step of its own


def test_an_envs_random_delay_is_not_a_step_of_the_script():
    # the env's jitter (paddysim.envs.randomize) waits before the script with a "delay":
    # it holds like a pause, but after: triggers count only the script's own steps
    m = Motion(10.0, 0.0, 0.0, [("delay", "stand", 0.1), ("hold", "squat", 0.1)],
               np.random.default_rng(0), posture="stand")
    for _ in range(20):
        m.step(0.02, lambda i: None)
    assert m.done and m.script_done == 1 and (m.x, m.y) == (10.0, 0.0)


def test_without_a_context_a_when_step_waits():
    m = _motion({"time": {"ge": 0.0}})
    for _ in range(10):
        m.step(0.02, lambda i: None)
    assert (m.x, m.y) == (10.0, 0.0) and m.step_index == 1


def test_distance_ttc_passes_and_after_are_measured_as_documented():
    # machine at the origin heading +x; footprint front 1.8 m ahead of the rear axle
    ctx = _context(vx=0.5, along=3.0, finished=lambda i: 2 if i == 4 else 0)
    assert ctx.distance_to_machine(7.8, 0.0) == pytest.approx(6.0)
    assert ctx.distance_to_machine(1.8 + 3.0, 0.75 + 4.0) == pytest.approx(5.0)
    assert ctx.distance_to_machine(0.5, 0.2) == 0.0  # inside the footprint
    assert ctx.time_to_collision(7.8, 0.0) == pytest.approx(12.0)
    assert ctx.time_to_collision(-5.0, 0.0) == math.inf  # behind a machine driving away
    assert _context().time_to_collision(7.8, 0.0) == math.inf  # standing machine
    cond = triggers.condition({"machine_passes": {"along": 3.0}, "after": {"actor": 4,
                                                                          "step": 2}}, None)
    assert cond.holds(0.0, 0.0, ctx)
    assert not cond.holds(0.0, 0.0, _context(vx=0.5, along=2.99, finished=ctx.finished))
    assert not cond.holds(0.0, 0.0, _context(along=3.0, finished=lambda i: 1))
    near = triggers.condition({"distance_to_machine": {"lt": 6.0},
                               "time_to_collision": {"le": 12.0}}, None)
    assert near.holds(7.79, 0.0, ctx) and not near.holds(7.8, 0.0, ctx)
