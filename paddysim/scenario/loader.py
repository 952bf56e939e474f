"""Find and load scenarios: a shipped name (``scenarios/NAME.yaml``, or a family under
``scenarios/families/NAME.yaml``) or a file path.

A family document (:mod:`paddysim.scenario.family`) loads as its member of the document's
``seed``; :meth:`Scenario.with_overrides` with another seed draws that member instead.
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from paddysim.scenario import schema
from paddysim.scenario.family import Family, is_family
from perception.errors import InputError
from perception.yamlio import MAX_BYTES, read_text_checked

SHIPPED_DIR = Path(os.environ.get("PADDYSIM_SCENARIOS",
                                  Path(__file__).resolve().parents[2] / "scenarios"))
FAMILIES_DIR = SHIPPED_DIR / "families"  # not in available(): a suite runs fixed scenarios


@dataclass
class Scenario:
    """A validated scenario: its name, source file and the resolved settings (a dict
    shaped like :data:`paddysim.scenario.schema.SCHEMA`, every default filled in).

    ``family`` is set when the file is a family: ``data`` is then the member of
    ``data["seed"]``, and ``overrides`` keeps the command-line overrides so that a member
    drawn for another seed gets them too."""

    name: str
    source: Path
    data: dict
    family: Family | None = None
    overrides: dict = field(default_factory=dict, repr=False)

    @property
    def seed(self) -> int:
        return int(self.data["seed"])

    @property
    def duration(self) -> float:
        return float(self.data["duration"])

    @property
    def tags(self) -> list[str]:
        return list(self.data["tags"])

    @property
    def description(self) -> str:
        return str(self.data["description"])

    def with_overrides(self, seed: int | None = None, duration: float | None = None,
                       size: tuple[int, int] | None = None, reflections: bool | None = None
                       ) -> Scenario:
        """A copy with command-line overrides applied; a family's ``seed`` picks its
        member (the earlier overrides kept)."""
        given = {k: v for k, v in (("seed", seed), ("duration", duration), ("size", size),
                                   ("reflections", reflections)) if v is not None}
        overrides = {**self.overrides, **given}
        if self.family is not None and seed is not None:
            data = self.family.resolve(seed)
            duration, size, reflections = (overrides.get(k) for k in
                                           ("duration", "size", "reflections"))
        else:
            data = copy.deepcopy(self.data)
        if seed is not None:
            data["seed"] = seed
        if duration is not None:
            data["duration"] = duration
        if size is not None:
            data["camera"]["width"], data["camera"]["height"] = size
        if reflections is not None:
            data["field"]["reflections"] = reflections
        return Scenario(self.name, self.source, data, self.family, overrides)

    def to_yaml(self) -> str:
        """The resolved scenario as YAML (what the run used)."""
        return yaml.safe_dump({"name": self.name, **self.data}, sort_keys=False)


def available() -> dict[str, Path]:
    """Shipped scenario names → files."""
    if not SHIPPED_DIR.is_dir():
        return {}
    return {p.stem: p for p in sorted(SHIPPED_DIR.glob("*.yaml"))}


def families() -> dict[str, Path]:
    """Shipped family names → files (``scenarios/families/*.yaml``)."""
    if not FAMILIES_DIR.is_dir():
        return {}
    return {p.stem: p for p in sorted(FAMILIES_DIR.glob("*.yaml"))}


def resolve_path(name_or_path: str) -> Path:
    """A shipped name (scenario or family) or a path → the file; an unknown name lists the
    shipped ones."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        if not path.is_file():
            raise InputError(f"{path}: no such scenario file")
        return path
    shipped = {**families(), **available()}
    if name_or_path not in shipped:
        names = ", ".join(available()) or "(none found)"
        fams = ", ".join(families())
        fams = f"; the families: {fams}" if fams else ""
        raise InputError(f"unknown scenario {name_or_path!r}; the shipped scenarios are: "
                         f"{names}{fams} (or give the path of a .yaml file)")
    return shipped[name_or_path]


def read_document(path: Path) -> tuple[object, dict]:
    """A scenario file's parsed document (its ``name`` key dropped) and line map."""
    text = read_text_checked(path, "scenario", MAX_BYTES)
    raw, lines = schema.parse(text, str(path))
    if isinstance(raw, dict):
        raw.pop("name", None)  # a resolved scenario.yaml carries its name; accept it back
    return raw, lines


def load_scenario(name_or_path: str) -> Scenario:
    """Load, validate and return a scenario (a family: its member of the document's seed);
    errors name the file, line and field."""
    path = resolve_path(name_or_path)
    raw, lines = read_document(path)
    if is_family(raw):
        fam = Family.from_document(raw, lines, str(path), path.stem)
        return Scenario(path.stem, path, fam.resolve(fam.default_seed), fam)
    data = schema.validate(raw, str(path), lines)
    return Scenario(path.stem, path, data)


def load_family(name_or_path: str) -> Family:
    """A family by shipped name or path; InputError when the file is a plain scenario."""
    path = resolve_path(name_or_path)
    raw, lines = read_document(path)
    if not is_family(raw):
        raise InputError(f"{path}: not a scenario family (it has no vary:, family: or "
                         "distribution such as {uniform: [a, b]}); the shipped families are: "
                         f"{', '.join(families()) or '(none)'}")
    return Family.from_document(raw, lines, str(path), path.stem)
