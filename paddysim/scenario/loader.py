"""Find and load scenarios: a shipped name (``scenarios/NAME.yaml``) or a file path."""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass
from pathlib import Path

import yaml

from paddysim.scenario import schema
from perception.errors import InputError
from perception.yamlio import MAX_BYTES, read_text_checked

SHIPPED_DIR = Path(os.environ.get("PADDYSIM_SCENARIOS",
                                  Path(__file__).resolve().parents[2] / "scenarios"))


@dataclass
class Scenario:
    """A validated scenario: its name, source file and the resolved settings (a dict
    shaped like :data:`paddysim.scenario.schema.SCHEMA`, every default filled in)."""

    name: str
    source: Path
    data: dict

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
        """A copy with command-line overrides applied."""
        data = copy.deepcopy(self.data)
        if seed is not None:
            data["seed"] = seed
        if duration is not None:
            data["duration"] = duration
        if size is not None:
            data["camera"]["width"], data["camera"]["height"] = size
        if reflections is not None:
            data["field"]["reflections"] = reflections
        return Scenario(self.name, self.source, data)

    def to_yaml(self) -> str:
        """The resolved scenario as YAML (what the run used)."""
        return yaml.safe_dump({"name": self.name, **self.data}, sort_keys=False)


def available() -> dict[str, Path]:
    """Shipped scenario names → files."""
    if not SHIPPED_DIR.is_dir():
        return {}
    return {p.stem: p for p in sorted(SHIPPED_DIR.glob("*.yaml"))}


def resolve_path(name_or_path: str) -> Path:
    """A shipped name or a path → the file; an unknown name lists the shipped ones."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        if not path.is_file():
            raise InputError(f"{path}: no such scenario file")
        return path
    shipped = available()
    if name_or_path not in shipped:
        names = ", ".join(shipped) or "(none found)"
        raise InputError(f"unknown scenario {name_or_path!r}; the shipped scenarios are: "
                         f"{names} (or give the path of a .yaml file)")
    return shipped[name_or_path]


def load_scenario(name_or_path: str) -> Scenario:
    """Load, validate and return a scenario; errors name the file, line and field."""
    path = resolve_path(name_or_path)
    text = read_text_checked(path, "scenario", MAX_BYTES)
    raw, lines = schema.parse(text, str(path))
    if isinstance(raw, dict):
        raw.pop("name", None)  # a resolved scenario.yaml carries its name; accept it back
    data = schema.validate(raw, str(path), lines)
    return Scenario(path.stem, path, data)
