"""The encounters family as YAML draws exactly what the Python generator it replaced drew:
the same resolved scenario, rng call for rng call, for seeds 0..199 of both splits, the
same split mapping and the same base settings; any family with splits works as
``NAME:SPLIT``."""

from __future__ import annotations

import numpy as np
import pytest

from paddysim.envs import family
from paddysim.envs.paddy_avoid import PaddyAvoidEnv
from paddysim.scenario.loader import load_family
from paddysim.scenario.schema import validate
from perception.errors import InputError


# ---- the generator as it was in Python (frozen here: do not edit) ----------------------
class Old:
    HELDOUT_EVERY = 5
    BASE = {"description": "randomised encounters (paddysim.envs.family)", "duration": 60.0,
            "transplanter": {"speed": 0.7, "start_pass": 8, "start_along": 6.0}}
    TEMPLATES = ("head_on", "crossing", "worker", "buffalo_crossing", "grazing")
    WEIGHTS = (0.3, 0.25, 0.2, 0.15, 0.1)

    @staticmethod
    def split_seed(seed, split):
        if split == "heldout":
            return seed - seed % Old.HELDOUT_EVERY
        return seed + 1 if seed % Old.HELDOUT_EVERY == 0 else seed

    @staticmethod
    def side(rng):
        return 1.0 if rng.random() < 0.5 else -1.0

    @staticmethod
    def crosser(rng, kind, ahead, side, max_pause, speed):
        u = rng.uniform
        x, s = u(*ahead), Old.side(rng)
        return {"kind": kind, "start": [x, s * u(*side)], "heading": -90.0 * s,
                "script": [{"pause": u(0.0, max_pause)},
                           {"walk_to": [x + rng.normal(0.0, 1.0), -s * u(*side)],
                            "speed": u(*speed)}]}

    @staticmethod
    def actor(kind, rng):
        u = rng.uniform
        if kind == "head_on":
            x, y = u(10.0, 18.0), rng.normal(0.0, 0.3)
            return {"kind": "farmer", "start": [x, y], "heading": 180.0,
                    "script": [{"pause": u(0.0, 6.0)},
                               {"walk_to": [u(-6.0, -3.0), y + rng.normal(0.0, 0.2)],
                                "speed": u(0.5, 1.0)}]}
        if kind == "crossing":
            return Old.crosser(rng, "farmer", (5.0, 16.0), (4.0, 7.0), 8.0, (0.6, 1.1))
        if kind == "worker":
            x, s = u(6.0, 16.0), Old.side(rng)
            posture = "squat" if rng.random() < 0.5 else "bend"
            return {"kind": "farmer", "start": [x, rng.normal(0.0, 0.4)], "heading": 90.0 * s,
                    "posture": posture,
                    "script": [{"posture": posture, "for": u(3.0, 12.0)},
                               {"walk_to": [x + rng.normal(0.0, 0.5), s * u(3.0, 5.0)],
                                "speed": u(0.5, 0.9)}]}
        if kind == "buffalo_crossing":
            return Old.crosser(rng, "buffalo", (8.0, 18.0), (5.0, 8.0), 6.0, (0.4, 0.8))
        return {"kind": "buffalo", "start": [u(6.0, 18.0), Old.side(rng) * u(2.8, 5.0)],
                "heading": u(0.0, 360.0), "posture": "graze",
                "script": [{"posture": "graze", "for": 600.0}]}

    @staticmethod
    def draw(name, seed):
        rng = np.random.default_rng(seed)
        n = 1 if rng.random() < 0.6 else 2
        actors = []
        for i in range(n):
            kind = Old.TEMPLATES[int(rng.choice(len(Old.TEMPLATES), p=Old.WEIGHTS))]
            a = Old.actor(kind, rng)
            a["yield"] = True
            a["id"] = i + 1
            actors.append(a)
        return validate(dict(Old.BASE, seed=int(seed) % (2**31 - 1), actors=actors), name, {})


def _same(new: dict, old: dict) -> bool:
    """Equal but for the description (the YAML says what the family is in words)."""
    return {k: v for k, v in new.items() if k != "description"} == \
        {k: v for k, v in old.items() if k != "description"}


@pytest.mark.parametrize("split", ["train", "heldout"])
def test_yaml_family_draws_exactly_the_old_scenarios(split):
    name = f"encounters:{split}"
    kinds = set()
    for s in range(200):
        seed = family.split_seed(s, split)
        assert seed == Old.split_seed(s, split)
        new, old = family.draw(name, seed).data, Old.draw(name, seed)
        assert _same(new, old), (seed, new["actors"], old["actors"])
        kinds |= {(a["kind"], a["posture"]) for a in new["actors"]}
    assert len(kinds) >= 4  # farmers, buffaloes, grazing and postures all drawn


def test_base_settings_and_split_constants_as_before():
    base = family.base_scenario("encounters:train")
    assert _same(base.data, validate(dict(Old.BASE, actors=[]), "x", {}))
    assert base.name == base.source == "encounters:train"
    fam = load_family("encounters")
    assert fam.modulo == family.HELDOUT_EVERY
    assert set(fam.splits) == set(family.SPLITS)
    assert family.FAMILIES == ("encounters",)
    assert family.parse("encounters:heldout") == ("encounters", "heldout")
    assert family.parse("encounters") is None and family.parse("crossing_farmer") is None
    assert family.parse("crossing_farmer:train") is None
    with pytest.raises(InputError, match="no split 'test'"):
        family.parse("encounters:test")


FAMILY = """description: a farmer at a drawn distance
duration: 20
family:
  modulo: 2
  splits: {train: [1], heldout: [0]}
actors:
  - kind: farmer
    start: [{uniform: [6, 12]}, 0]
    heading: 180
"""


def test_another_yaml_family_works_as_name_split_in_the_env(tmp_path):
    path = tmp_path / "near.yaml"
    path.write_text(FAMILY)
    assert family.parse(f"{path}:train") == (str(path), "train")
    assert family.split_seed(4, "train", f"{path}:train") == 5
    env = PaddyAvoidEnv(scenario=f"{path}:heldout")
    starts = []
    for seed in range(3):
        env.reset(seed=seed)
        member = family.split_seed(env.episode_seed, "heldout", str(path))
        assert member % 2 == 0
        want = load_family(str(path)).resolve(member)["actors"][0]["start"]
        assert env.world.scenario.data["actors"][0]["start"] == want
        starts.append(want)
    env.close()
    assert len({tuple(s) for s in starts}) == 3
    assert env.scenario.duration == 20.0


def test_a_family_varying_settings_outside_actors_is_refused_as_name_split(tmp_path):
    path = tmp_path / "fast.yaml"
    path.write_text(FAMILY.replace("duration: 20", "duration: {uniform: [10, 20]}"))
    with pytest.raises(InputError, match="varies settings outside actors"):
        family.base_scenario(f"{path}:train")
