"""Scenario families as env scenarios: ``NAME:SPLIT`` (``encounters:train``,
``encounters:heldout``) draws a fresh member every episode from the family's split.

The families are YAML (``scenarios/families/NAME.yaml``, read by
:mod:`paddysim.scenario.family`); this module maps the env's names onto them. The shipped
``encounters`` family (one or two farmers or buffaloes from weighted templates, every
actor yielding) declares its split in its file: a seed ``v`` is held out when
``v % HELDOUT_EVERY == 0`` and a training seed otherwise, so an env on
``encounters:train`` never draws a held-out scenario and one on ``encounters:heldout``
draws only those. Any family file with ``family.splits`` works the same way, by shipped
name or path (``my/family.yaml:train``).
"""

from __future__ import annotations

import os
from pathlib import Path

from paddysim.scenario import Scenario
from paddysim.scenario.family import Family, is_family
from paddysim.scenario.loader import (
    FAMILIES_DIR,
    families,
    load_family,
    read_document,
    resolve_path,
)

SPLITS = ("train", "heldout")  # encounters' splits
HELDOUT_EVERY = 5  # encounters' family.modulo (a test holds the two together)
DEFAULT = "encounters"  # the family of split_seed's callers that name none
_CACHE: dict[tuple[str, int, int], Family] = {}


def __getattr__(name: str):
    if name == "FAMILIES":  # the shipped families that declare splits, read when asked
        return tuple(n for n in families() if _family(n).splits)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _family(name: str) -> Family:
    """The family of a shipped name or file, parsed once per file version."""
    shipped = FAMILIES_DIR / f"{name}.yaml"  # no directory listing on each episode's draw
    path = shipped if "/" not in name and shipped.is_file() else resolve_path(name)
    stat = os.stat(path)
    key = (str(Path(path).resolve()), stat.st_mtime_ns, stat.st_size)
    if key not in _CACHE:
        _CACHE[key] = load_family(str(path))
    return _CACHE[key]


def _is_family_name(name: str) -> bool:
    if name in families():
        return True
    path = Path(name)
    return path.suffix in (".yaml", ".yml") and path.is_file() and \
        is_family(read_document(path)[0])


def parse(name: str) -> tuple[str, str] | None:
    """``"encounters:train"`` → ("encounters", "train"); None for anything else; a known
    family with a split it does not declare is an InputError."""
    family, sep, split = name.rpartition(":")
    if not sep or not family or not _is_family_name(family):
        return None
    _family(family).check_split(split)
    return family, split


def split_seed(seed: int, split: str, name: str = DEFAULT) -> int:
    """The seed of ``split`` that ``seed`` maps to (itself when it already belongs) in
    family ``name`` (a family name, or ``NAME:SPLIT``)."""
    return _family(_strip(name)).split_seed(seed, split)


def base_scenario(name: str) -> Scenario:
    """The family's settings without actors (camera, time step, machine)."""
    return Scenario(name, name, _family(_strip(name)).without_actors())


def draw(name: str, seed: int) -> Scenario:
    """The scenario of ``seed`` (already in the right split) in family ``name``."""
    data = _family(_strip(name)).resolve(seed)
    data["seed"] = int(seed) % (2**31 - 1)
    return Scenario(name, name, data)


def _strip(name: str) -> str:
    family, sep, _ = name.rpartition(":")
    return family if sep and family else name
