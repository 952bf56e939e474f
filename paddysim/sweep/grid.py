"""The grid of a sweep: ``--seeds`` and ``--set`` parsed, expanded into one :class:`RunSpec`
per combination (scenarios × seeds × the cartesian product of the settings), each with a
stable run key.

The key is ``SCENARIO-sSEED-HASH``: HASH is the first 10 hex digits of the SHA-1 of the
canonical JSON of everything that changes a run's result (scenario name, seed, settings,
frames, scoring thresholds). The same command gives the same keys in any process on any
machine, which is what resuming relies on.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import re
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

from paddysim.util.settings import parse_value
from perception.errors import InputError
from perception.metrics.score import MIN_HEIGHT, MIN_VISIBILITY

MAX_SEEDS = 1_000_000


def parse_seeds(text: str) -> list[int]:
    """``0-99``, ``0,3,5`` or a mix such as ``0-4,10,20-22`` → sorted unique seeds."""
    seeds: set[int] = set()
    for part in (p.strip() for p in str(text).split(",")):
        m = re.fullmatch(r"(\d+)(?:\s*-\s*(\d+))?", part)
        if not m:
            raise InputError(f"--seeds {text!r}: {part!r} is not a seed (N) or a range (A-B) "
                             "of whole numbers 0 or more, e.g. 0-99 or 0,3,5")
        lo = int(m[1])
        hi = int(m[2]) if m[2] is not None else lo
        if hi < lo:
            raise InputError(f"--seeds {text!r}: the range {part!r} runs backwards")
        if hi - lo + 1 + len(seeds) > MAX_SEEDS:
            raise InputError(f"--seeds {text!r}: more than {MAX_SEEDS} seeds")
        seeds.update(range(lo, hi + 1))
    return sorted(seeds)


def parse_setting(text: str) -> tuple[str, list]:
    """``key=v1,v2`` → (key, [v1, v2]); each value is a YAML scalar (numbers, true/false,
    null) or a plain string."""
    key, sep, values = str(text).partition("=")
    key = key.strip()
    if not sep or not key:
        raise InputError(f"--set {text!r}: expected KEY=VALUE[,VALUE…], "
                         "e.g. tracker.max_age=15,30")
    items = [v.strip() for v in values.split(",")]
    if any(v == "" for v in items):
        raise InputError(f"--set {text!r}: an empty value (check the commas)")
    parsed: list = []
    for v in items:
        value = parse_value(v)
        if value not in parsed:
            parsed.append(value)
    return key, parsed


def parse_settings(items: Sequence[str]) -> dict[str, list]:
    """Every ``--set`` (in order); a key given twice is an error."""
    out: dict[str, list] = {}
    for item in items:
        key, values = parse_setting(item)
        if key in out:
            raise InputError(f"--set {key}: given twice; list its values in one --set "
                             f"({key}=v1,v2)")
        out[key] = values
    return out


def check_setting_keys(settings: dict[str, list]) -> None:
    """InputError naming the first key that the perception config does not have."""
    from paddysim.loop import pipeline

    for key, values in settings.items():
        try:
            pipeline.set_dotted(pipeline.default_config(), key, values[0])
        except InputError as err:
            raise InputError(f"--set {key}: {err}") from None
        if ".options." in f".{key}":
            continue  # a plug-in's own setting: any key
        node = pipeline.default_config()
        for k in key.split("."):
            node = node[k]
        if isinstance(node, dict):
            raise InputError(f"--set {key}: names a group of settings; give one setting "
                             f"such as {key}.{next(iter(node), 'x')}")


@dataclass(frozen=True)
class RunOptionsSpec:
    """The options every run of a sweep shares (part of the run key)."""

    frames: int | None = None
    min_visibility: float = MIN_VISIBILITY
    min_height: float = MIN_HEIGHT


@dataclass
class RunSpec:
    """One run of a sweep: everything a worker needs, JSON-serialisable.

    ``scenario_data`` is the scenario as validated by the parent (seed applied), so that a
    worker on another machine needs no scenario file; ``run_dir`` is where report.json
    goes (None: nowhere)."""

    key: str
    scenario: str
    seed: int
    settings: dict = field(default_factory=dict)
    options: RunOptionsSpec = field(default_factory=RunOptionsSpec)
    scenario_data: dict | None = None
    scenario_source: str = ""
    run_dir: str | None = None
    video: bool = False
    keep_files: bool = False
    replay: str | None = None  # a recorded run folder: the tracker on its det.txt
    labels: dict = field(default_factory=dict)  # row columns that are not settings (replays)

    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> RunSpec:
        data = dict(data)
        data["options"] = RunOptionsSpec(**data.get("options") or {})
        return cls(**data)


def run_key(scenario: str, seed: int, settings: dict, options: RunOptionsSpec) -> str:
    """``SCENARIO-sSEED-HASH`` (see the module docstring)."""
    canonical = json.dumps({"scenario": scenario, "seed": int(seed),
                            "settings": {k: settings[k] for k in sorted(settings)},
                            "options": asdict(options)},
                           sort_keys=True, separators=(",", ":"), default=str)
    digest = hashlib.sha1(canonical.encode("utf-8")).hexdigest()[:10]
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", scenario)[:60]
    return f"{safe}-s{int(seed)}-{digest}"


def combinations(settings: dict[str, list]) -> list[dict]:
    """The cartesian product of the ``--set`` values, in ``--set`` order ([{}] if none)."""
    keys = list(settings)
    return [dict(zip(keys, values, strict=True))
            for values in itertools.product(*(settings[k] for k in keys))] or [{}]


def expand(scenarios: Sequence[str], seeds_by_scenario: dict[str, list[int]],
           settings: dict[str, list], options: RunOptionsSpec) -> list[RunSpec]:
    """Every combination, scenario-major, then seed, then settings in ``--set`` order;
    duplicates (same key) once."""
    combos = combinations(settings)
    specs: dict[str, RunSpec] = {}
    for name in scenarios:
        for seed in seeds_by_scenario[name]:
            for combo in combos:
                key = run_key(name, seed, combo, options)
                specs.setdefault(key, RunSpec(key=key, scenario=name, seed=seed,
                                              settings=combo, options=options))
    return list(specs.values())
