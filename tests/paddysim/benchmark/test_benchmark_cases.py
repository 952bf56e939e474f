"""The shipped benchmark cases: each loads through the scenario schema, and v1 has what
it promises."""

from __future__ import annotations

import pytest

from paddysim.hazard.benchmark_cases import BENCHMARK_DIR, load_cases, versions
from paddysim.scenario.loader import available, load_scenario
from perception.errors import InputError

V1 = sorted((BENCHMARK_DIR / "v1").glob("*.yaml"))


@pytest.mark.parametrize("path", V1, ids=[p.stem for p in V1])
def test_every_case_loads_through_the_schema(path):
    scenario = load_scenario(str(path))
    assert scenario.tags[0] in ("hazard", "hazard_free")
    assert scenario.description


def test_v1_has_sixteen_hazards_and_hazard_free_cases():
    cases = load_cases("v1")
    hazards = [c for c in cases if c.kind == "hazard"]
    free = [c for c in cases if c.kind == "hazard_free"]
    assert len(hazards) >= 16 and len(free) >= 2
    assert "v1" in versions()
    names = {c.name for c in cases}
    for want in ("crossing_near_slow", "crossing_far_fast", "head_on", "walking_along_lane",
                 "squatting_in_lane", "bending_in_lane", "hidden_by_seedlings",
                 "behind_buffalo", "two_farmers_crossing", "buffalo_herd", "headland_turn",
                 "low_sun_near_crossing", "overcast_near_crossing", "haze_far_crossing",
                 "camera_jitter_crossing", "free_empty_field", "free_farmer_off_lane"):
        assert want in names


def test_cases_stay_out_of_the_suite_set():
    """`paddysim suite` runs scenarios/*.yaml: no case is among them, none shares a name."""
    shipped = available()
    assert not set(shipped) & {p.stem for p in V1}
    assert all(p.parent == BENCHMARK_DIR.parent for p in shipped.values())


def test_crossings_differ_only_in_speed():
    """The crossings at three speeds share one geometry (the trigger times them)."""
    def body(name):
        data = load_scenario(str(BENCHMARK_DIR / "v1" / f"{name}.yaml")).data
        return data["actors"], data["transplanter"]["speed"]

    slow, mid, fast = (body(f"crossing_near_{s}") for s in ("slow", "mid", "fast"))
    assert slow[0] == mid[0] == fast[0]
    assert (slow[1], mid[1], fast[1]) == (0.4, 0.7, 1.0)


def test_unknown_version_or_case_names_what_exists():
    with pytest.raises(InputError, match="v1"):
        load_cases("v0")
    with pytest.raises(InputError, match="head_on"):
        load_cases("v1", ["nope"])


def test_each_case_names_its_scene_condition():
    from paddysim.hazard.benchmark_cases import case_condition

    assert case_condition({}) == "noon"
    assert case_condition({"conditions": {"preset": "haze"}}) == "haze"
    assert case_condition({"conditions": {"sky": [1, 2, 3]}}) == "custom"
    assert case_condition({"camera": {"jitter_pitch_deg": 1.5, "jitter_roll_deg": 0.0}}) \
        == "noon+jitter"
    conditions = {c.name: c.condition for c in load_cases("v1")}
    assert conditions["low_sun_near_crossing"] == "low_sun"
    assert conditions["overcast_near_crossing"] == "overcast"
    assert conditions["haze_far_crossing"] == "haze"
    assert conditions["camera_jitter_crossing"] == "noon+jitter"
    assert conditions["crossing_near_mid"] == "noon"
