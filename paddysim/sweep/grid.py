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
from perception.settings import Group, Setting, check_dotted, defaults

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
    """InputError naming the first key that the perception config does not have, or that
    names a group, or whose values the settings schema refuses (each value is checked)."""
    from paddysim.loop import pipeline
    from perception.settings import lookup

    for key, values in settings.items():
        try:
            pipeline.set_dotted(pipeline.default_config(), key, values[0])
            node = lookup(pipeline.SCHEMA, key)
        except InputError as err:
            raise InputError(f"--set {key}: {err}") from None
        if isinstance(node, Group):
            first = next(iter(node.keys()), "x")
            raise InputError(f"--set {key}: names a group of settings; give one setting "
                             f"such as {key}.{first}")
        if node is None:
            continue  # a plug-in's own setting: any key (its OPTIONS are checked at build)
        if settings.get("tracker.kind"):
            continue  # checked per row, with the ranges of the row's tracker kind
        for value in values:
            config = pipeline.default_config()
            pipeline.set_dotted(config, key, value)
            check_dotted(pipeline.SCHEMA, config, key, "--set")


# the perception settings a sweep run changes, unless --set says otherwise (one thread
# each: the runs themselves are the parallelism)
SWEEP = Group("sweep", "the perception defaults of a sweep's runs (unless --set says "
              "otherwise)", {
    "detector.threads": Setting("int", 1, "detector threads per run", minimum=1, maximum=256),
    "encoder.threads": Setting("int", 1, "encoder threads per run", minimum=1, maximum=256),
})
SWEEP_DEFAULTS = defaults(SWEEP)


def sweep_config(settings: dict, where: str = "--set") -> dict:
    """The default perception config with the sweep defaults and ``settings`` applied,
    every value checked against the settings schema (InputError naming ``where`` and the
    key)."""
    from paddysim.loop import pipeline

    config = pipeline.default_config()
    for key, value in {**SWEEP_DEFAULTS, **settings}.items():
        try:
            pipeline.set_dotted(config, key, value)
        except InputError as err:
            raise InputError(f"{where} {key}: {err}") from None
    for key in settings:
        check_dotted(pipeline.SCHEMA, config, key, where)
    return pipeline.merge_config(config, where=where)


def check_rows(settings: dict[str, list], where: str = "--set") -> None:
    """Every row of the grid checked against the settings schema (the sweep defaults
    applied), before the first run: InputError naming the key and value of the first bad
    row."""
    for combo in combinations(settings):
        sweep_config(combo, where)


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
