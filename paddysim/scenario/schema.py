"""The scenario schema and a validator that names the file, line and field of an error.

The schema is data: a mapping of key → :class:`Field`. Validation fills in defaults and
returns a plain dict; it raises :class:`perception.errors.InputError` with
``FILE, line N, field a.b[2].c: what is wrong`` on the first problem found.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from perception.errors import InputError
from perception.settings import Group, Setting
from perception.yamlio import dotted_path, parse_yaml

Number = (int, float)

@dataclass(frozen=True)
class Field:
    """One key: ``kind`` is float, int, str, bool, 'vec2', 'vec3', 'rgb', 'range',
    'strlist', a nested schema dict, or ('list', item-spec). """

    kind: Any
    default: Any = None
    required: bool = False
    choices: tuple | None = None
    minimum: float | None = None
    maximum: float | None = None
    absent_none: bool = False  # a nested mapping that is None when the key is absent
    nonempty: bool = False  # a nested mapping, when given, needs one of its keys set
    omit_absent: bool = False  # absent (or null): no key in the validated mapping at all


# the camera block: its settings are declared once, here, and CameraConfig
# (paddysim.sensors.camera) reads its defaults from them
CAMERA = Group("camera", "the transplanter's camera (scenario key camera)", {
    "width": Setting("int", 640, "image width", "px", minimum=32, maximum=4096),
    "height": Setting("int", 480, "image height", "px", minimum=32, maximum=4096),
    "hfov_deg": Setting("float", 62.0, "horizontal field of view", "deg", minimum=10,
                        maximum=150),
    "mount_height": Setting("float", 1.3, "above the water", "m", minimum=0.3, maximum=5),
    "pitch_deg": Setting("float", 12.0, "downwards", "deg", minimum=-30, maximum=80),
    "rate": Setting("float", 10.0, "frames per second", "Hz", minimum=0.5, maximum=60),
    "jitter_pitch_deg": Setting("float", 0.0, "sigma of the per-frame pitch jitter", "deg",
                                minimum=0, maximum=10),
    "jitter_roll_deg": Setting("float", 0.0, "sigma of the per-frame roll jitter", "deg",
                               minimum=0, maximum=10),
})


def _field(setting: Setting) -> Field:
    """A scenario :class:`Field` of a schema :class:`Setting` (numbers)."""
    return Field(int if setting.kind == "int" else float, setting.default,
                 minimum=setting.minimum, maximum=setting.maximum)


GPS = {"sigma": Field(float, 0.02, minimum=0), "rate": Field(float, 10.0, minimum=0.1),
       "heading_sigma": Field(float, 0.005, minimum=0),
       "dropout": Field(float, 0.0, minimum=0, maximum=1)}
STEP_KEYS = ("walk_to", "pause", "posture", "turn_to", "wander", "follow")


def _comparison() -> Field:
    """``{lt|le|gt|ge: number}`` (one or more, all must hold) of a quantity >= 0."""
    return Field(absent_none=True, nonempty=True, omit_absent=True, kind={
        op: Field(float, None, minimum=0, omit_absent=True) for op in ("lt", "le", "gt", "ge")})


# a step that starts when a condition holds (paddysim.world.triggers says what each key
# measures); all given keys must hold. Only given keys appear in the validated mapping.
WHEN = {
    "distance_to_machine": _comparison(),  # m, actor root to the machine's footprint
    "time_to_collision": _comparison(),  # s, at the machine's current velocity
    "machine_passes": Field(absent_none=True, nonempty=True, omit_absent=True, kind={
        "along": Field(float, None, minimum=0, omit_absent=True),  # m along the path
        "point": Field("vec2", omit_absent=True)}),  # [ahead, left] m, projected on it
    # another actor finished its script step (counted from 1)
    "after": Field(absent_none=True, omit_absent=True, kind={
        "actor": Field(int, required=True, minimum=1),
        "step": Field(int, required=True, minimum=1)}),
    "time": _comparison(),  # s since the scenario start
}
STEP = {
    "walk_to": Field("vec2"), "speed": Field(float, None, minimum=0.05, maximum=3.0),
    "pause": Field(float, None, minimum=0), "posture": Field(str), "for": Field(float, None,
                                                                                minimum=0),
    "turn_to": Field(float), "wander": Field(absent_none=True, kind={
        "radius": Field(float, 3.0, minimum=0.1), "for": Field(float, 10.0, minimum=0),
        "speed": Field(float, 0.6, minimum=0.05, maximum=3.0)}),
    "follow": Field(absent_none=True, kind={
        "actor": Field(int, required=True, minimum=1), "distance": Field(float, 2.0, minimum=0.3),
        "for": Field(float, 1e9, minimum=0), "speed": Field(float, 1.0, minimum=0.05,
                                                            maximum=3.0)}),
    # absent: no key in the validated step, so resolved scenario.yaml files stay as they were
    "when": Field(absent_none=True, nonempty=True, omit_absent=True, kind=WHEN),
}
FARMER_LOOKS = ("shirt", "trousers", "skin", "sleeves", "rolled", "build")
BUFFALO_LOOKS = ("hide", "socks", "horns")
ACTOR = {
    "kind": Field(str, required=True, choices=("farmer", "buffalo")),
    "id": Field(int, None, minimum=1),
    "start": Field("vec2", required=True),
    "heading": Field(float, 0.0),
    "height": Field(float, None, minimum=1.5, maximum=1.85),
    "shoulder": Field(float, None, minimum=1.3, maximum=1.5),
    "hat": Field(bool, None),
    # what tells look-alikes apart (paddysim.world.farmer / buffalo); absent keys keep the
    # looks drawn from the scenario's seed, so older files render as they did
    "looks": Field(absent_none=True, kind={
        "shirt": Field("rgb", None), "trousers": Field("rgb", None), "skin": Field("rgb", None),
        "sleeves": Field(str, None, choices=("short", "long")), "rolled": Field(bool, None),
        "build": Field(float, None, minimum=0.85, maximum=1.15),
        "hide": Field("rgb", None), "socks": Field(bool, None),
        "horns": Field(float, None, minimum=0.7, maximum=1.3)}),
    "posture": Field(str, None),
    "script": Field(("list", STEP), []),
    # stop or step around the machine instead of walking through it (paddysim.world.yielding)
    "yield": Field(bool, False),
}
# scene conditions in image space (paddysim.sensors.conditions: what each key does and the
# presets' values); a key given replaces the preset's, None keeps it
CONDITIONS = {
    "preset": Field(str, None, choices=("noon", "low_sun", "overcast", "haze")),
    "sun_elevation_deg": Field(float, None, minimum=0, maximum=90),  # replaces sun.direction's
    "sun_azimuth_deg": Field(float, None, minimum=-180, maximum=180),  # from ahead, + = left
    "light_color": Field("rgb", None), "light_intensity": Field(float, None, minimum=0,
                                                                maximum=3),
    "sky_zenith": Field("rgb", None), "sky_horizon": Field("rgb", None),
    "shadows": Field(bool, None), "ambient": Field(float, None, minimum=0, maximum=1),
    "glare": Field(float, None, minimum=0, maximum=2),
    "glare_spread_deg": Field(float, None, minimum=0.5, maximum=45),
    "haze": Field(absent_none=True, kind={"color": Field("rgb", None),
                                          "density": Field(float, None, minimum=0, maximum=1)}),
    "exposure": Field(absent_none=True, kind={
        "gain": Field(float, None, minimum=0.1, maximum=4),
        "contrast": Field(float, None, minimum=0, maximum=3),
        "gamma": Field(float, None, minimum=0.2, maximum=5),
        "saturation": Field(float, None, minimum=0, maximum=2),
        "noise": Field(float, None, minimum=0, maximum=50)}),  # sigma, 8-bit levels
}
SCHEMA = {
    "description": Field(str, ""),
    "seed": Field(int, 0, minimum=0),
    "duration": Field(float, 10.0, minimum=0.1, maximum=3600),
    "time_step": Field(float, 0.02, minimum=0.001, maximum=0.1),
    "tags": Field("strlist", []),
    "camera": Field({name: _field(s) for name, s in CAMERA.settings.items()}),
    "field": Field({
        "size": Field("vec2", [60.0, 60.0]),
        "turbidity": Field(float, 0.55, minimum=0, maximum=1),
        "water_rgb": Field("rgb", [0.36, 0.35, 0.26]),
        "seedling_height": Field("range", [0.15, 0.30]),
        "seedling_rgb": Field("rgb", [0.32, 0.58, 0.2]),
        "reflections": Field(bool, True),
        "ripples": Field(bool, True)}),
    "sun": Field({"direction": Field("vec3", [0.4, 0.3, 1.0])}),
    # absent: no key in the validated scenario, and frames render as without conditions
    "conditions": Field(CONDITIONS, absent_none=True, omit_absent=True),
    "transplanter": Field({
        "speed": Field(float, 0.7, minimum=0, maximum=3),
        "start_pass": Field(int, 8, minimum=0),
        "start_along": Field(float, 8.0, minimum=0),
        "passes": Field(int, 30, minimum=1),
        "row_length": Field(float, 50.0, minimum=5),
        "margin": Field(float, 4.0, minimum=0.5),
        "lookahead": Field(float, 1.6, minimum=0.3),
        "slip": Field(float, 0.05, minimum=0, maximum=0.5),
        "gps": Field(GPS)}),
    "actors": Field(("list", ACTOR), []),
    "expect": Field(dict, {}),
}


class _Validator:
    def __init__(self, source: str, lines: dict[tuple, int]) -> None:
        self.source, self.lines = source, lines

    def fail(self, path: tuple, message: str) -> None:
        line = None
        probe = path
        while probe and line is None:
            line = self.lines.get(probe)
            probe = probe[:-1]
        where = f"{self.source}, line {line}" if line else self.source
        raise InputError(f"{where}, field {_dotted(path) or '(top level)'}: {message}")

    def mapping(self, value: Any, schema: dict, path: tuple) -> dict:
        if value is None:
            value = {}
        if not isinstance(value, dict):
            self.fail(path, f"expected a mapping of keys, got {type(value).__name__}")
        for key in value:
            if key not in schema:
                known = ", ".join(sorted(schema))
                self.fail(path + (key,), f"unknown key {key!r} (known keys: {known})")
        out = {}
        for key, spec in schema.items():
            if key in value:
                got = self.value(value[key], spec, path + (key,))
                if got is not None or not spec.omit_absent:
                    out[key] = got
            elif spec.omit_absent:
                continue
            elif spec.required:
                self.fail(path, f"missing required key {key!r}")
            elif isinstance(spec.kind, dict) and not spec.absent_none:
                out[key] = self.mapping({}, spec.kind, path + (key,))
            else:
                out[key] = spec.default
        return out

    def value(self, v: Any, spec: Field, path: tuple) -> Any:
        kind = spec.kind
        if spec.nonempty and (v is None or v == {}):
            self.fail(path, f"empty; give at least one of {', '.join(kind)}")
        if v is None and not spec.required and (spec.absent_none or not isinstance(kind, dict)):
            return None if spec.absent_none else spec.default
        if isinstance(kind, dict):
            out = self.mapping(v, kind, path)
            if spec.nonempty and all(x is None for x in out.values()):
                self.fail(path, f"empty; give at least one of {', '.join(kind)}")
            return out
        if isinstance(kind, tuple) and kind[0] == "list":
            if not isinstance(v, list):
                self.fail(path, f"expected a list, got {type(v).__name__}")
            return [self.mapping(item, kind[1], path + (i,)) for i, item in enumerate(v)]
        if kind is float:
            if isinstance(v, bool) or not isinstance(v, Number):
                self.fail(path, f"expected a number, got {v!r}")
            v = float(v)
            if not math.isfinite(v):
                self.fail(path, f"expected a finite number, got {v!r}")
        elif kind is int:
            if isinstance(v, float) and v.is_integer():  # 1e3 (a YAML 1.2 float) → 1000
                v = int(v)
            if isinstance(v, bool) or not isinstance(v, int):
                self.fail(path, f"expected an integer, got {v!r}")
        elif kind is bool:
            if not isinstance(v, bool):
                self.fail(path, f"expected true or false, got {v!r}")
        elif kind is str:
            if not isinstance(v, str):
                self.fail(path, f"expected a string, got {v!r}")
        elif kind is dict:
            if not isinstance(v, dict):
                self.fail(path, f"expected a mapping, got {type(v).__name__}")
        elif kind == "strlist":
            if not isinstance(v, list) or not all(isinstance(s, str) for s in v):
                self.fail(path, f"expected a list of strings, got {v!r}")
        elif kind in ("vec2", "vec3", "rgb", "range"):
            n = {"vec2": 2, "vec3": 3, "rgb": 3, "range": 2}[kind]
            if not isinstance(v, list) or len(v) != n or not all(
                    isinstance(x, Number) and not isinstance(x, bool) for x in v):
                self.fail(path, f"expected a list of {n} numbers, got {v!r}")
            v = [float(x) for x in v]
            if not all(math.isfinite(x) for x in v):
                self.fail(path, f"expected finite numbers, got {v}")
            if kind == "rgb" and not all(0 <= x <= 1 for x in v):
                self.fail(path, f"colour components must lie in 0..1, got {v}")
            if kind == "range" and v[0] > v[1]:
                self.fail(path, f"a range needs low <= high, got {v}")
        if spec.choices is not None and v not in spec.choices:
            self.fail(path, f"{v!r} is not one of {', '.join(map(str, spec.choices))}")
        if spec.minimum is not None and isinstance(v, Number) and v < spec.minimum:
            self.fail(path, f"{v} is below the minimum {spec.minimum}")
        if spec.maximum is not None and isinstance(v, Number) and v > spec.maximum:
            self.fail(path, f"{v} is above the maximum {spec.maximum}")
        return v


def _check_triggers(v: _Validator, actors: list[dict]) -> None:
    """What the field table cannot see in ``when`` mappings: bounds that can never hold,
    ``machine_passes`` with both along and point, ``after`` naming an unknown
    actor or step, and steps that wait on each other in a circle (they would never start)."""
    index = {actor["id"]: i for i, actor in enumerate(actors)}
    waits: dict[tuple[int, int], tuple[int, int]] = {}  # (actor i, step j) -> (i', j')
    for i, actor in enumerate(actors):
        for j, step in enumerate(actor["script"]):
            when = step.get("when")
            if when is None:
                continue
            path = ("actors", i, "script", j, "when")
            for key in ("distance_to_machine", "time_to_collision", "time"):
                if key in when:
                    _check_bounds(v, when[key], path + (key,))
            if len(when.get("machine_passes", {})) > 1:
                v.fail(path + ("machine_passes",), "give along (m along the path) or point "
                       "([ahead, left] m), not both")
            after = when.get("after")
            if after is None:
                continue
            other = index.get(after["actor"])
            if other is None:
                known = ", ".join(map(str, sorted(index)))
                v.fail(path + ("after", "actor"), f"no actor with id {after['actor']} (the "
                       f"actors' ids are {known})")
            n = len(actors[other]["script"])
            if after["step"] > n:
                v.fail(path + ("after", "step"), f"step {after['step']} is out of range: actor "
                       f"{after['actor']} has {n} script step{'s' * (n != 1)} (counted from 1)")
            waits[(i, j)] = (other, after["step"] - 1)
    for start in waits:  # step (i, j) starts after (i, j - 1) and what it waits for end
        seen, todo = set(), [start]
        while todo:
            i, j = todo.pop()
            for node in ((i, j - 1), waits.get((i, j))):
                if node is None or node[1] < 0:
                    continue
                if node == start:
                    i0, j0 = start
                    v.fail(("actors", i0, "script", j0, "when", "after"),
                           f"actor {actors[i0]['id']} step {j0 + 1} waits, through after: "
                           "triggers, for itself to finish: it would never start")
                if node not in seen:
                    seen.add(node)
                    todo.append(node)


def _check_bounds(v: _Validator, bounds: dict, path: tuple) -> None:
    """A comparison mapping whose lower bound lies above its upper bound never holds."""
    lows = [(bounds[k], k) for k in ("gt", "ge") if k in bounds]
    highs = [(bounds[k], k) for k in ("lt", "le") if k in bounds]
    if not lows or not highs:
        return
    low, low_op = max(lows, key=lambda b: (b[0], b[1] == "gt"))
    high, high_op = min(highs, key=lambda b: (b[0], b[1] == "le"))
    strict = low_op == "gt" or high_op == "lt"
    if low > high or (low == high and strict):
        v.fail(path, f"{low_op} {low:g} and {high_op} {high:g} can never both hold")


def _dotted(path: tuple) -> str:
    return dotted_path(path)


def parse(text: str, source: str) -> tuple[dict, dict[tuple, int]]:
    """YAML text → (raw value, path → line) through :func:`perception.yamlio.parse_yaml`
    (safe, size- and alias-bounded); every problem is an InputError naming the line."""
    raw, lines = parse_yaml(text, source)
    return raw if raw is not None else {}, lines


def validate(raw: Any, source: str, lines: dict[tuple, int]) -> dict:
    """Check ``raw`` against :data:`SCHEMA`; defaults filled in."""
    v = _Validator(source, lines)
    data = v.mapping(raw, SCHEMA, ())
    ids = set()
    for i, actor in enumerate(data["actors"]):
        actor_id = actor["id"] if actor["id"] is not None else i + 1
        if actor_id in ids:
            v.fail(("actors", i, "id"), f"actor id {actor_id} is used twice")
        ids.add(actor_id)
        actor["id"] = actor_id
        postures = ("stand", "walk", "squat", "bend") if actor["kind"] == "farmer" else \
            ("stand", "walk", "graze")
        if actor["posture"] is not None and actor["posture"] not in postures:
            v.fail(("actors", i, "posture"), f"{actor['posture']!r} is not a {actor['kind']} "
                   f"posture ({', '.join(postures)})")
        own = FARMER_LOOKS if actor["kind"] == "farmer" else BUFFALO_LOOKS
        for key, value in (actor["looks"] or {}).items():
            if value is not None and key not in own:
                v.fail(("actors", i, "looks", key), f"a {actor['kind']}'s looks take "
                       f"{', '.join(own)}, not {key!r}")
        for j, step in enumerate(actor["script"]):
            path = ("actors", i, "script", j)
            present = [k for k in STEP_KEYS if step.get(k) is not None]
            if len(present) != 1:
                v.fail(path, "each script step needs exactly one of "
                       f"{', '.join(STEP_KEYS)} (got {', '.join(present) or 'none'})")
            if step["posture"] is not None and step["posture"] not in postures:
                v.fail(path + ("posture",), f"{step['posture']!r} is not a {actor['kind']} "
                       f"posture ({', '.join(postures)})")
    for i, actor in enumerate(data["actors"]):
        for j, step in enumerate(actor["script"]):
            if step["follow"] is not None and step["follow"]["actor"] not in ids:
                v.fail(("actors", i, "script", j, "follow", "actor"),
                       f"no actor with id {step['follow']['actor']}")
    _check_triggers(v, data["actors"])
    for key, bounds in data["expect"].items():
        if not isinstance(bounds, dict) or not set(bounds) <= {"min", "max"} or not bounds:
            v.fail(("expect", key), "an expectation is a mapping with min and/or max")
        for b in bounds.values():
            if isinstance(b, bool) or not isinstance(b, Number) or not math.isfinite(b):
                v.fail(("expect", key), f"bounds must be numbers, got {b!r}")
    return data
