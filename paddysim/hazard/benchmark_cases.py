"""The hazard benchmark's cases: scenario files under ``scenarios/benchmark/VERSION/``.

A version is a folder of plain scenario files (kept out of ``scenarios/*.yaml``, so the
suite's set is unchanged). A case is a file; its name is the file's stem; its first tag
says what it is: ``hazard`` (someone or something gets in the machine's way) or
``hazard_free`` (nothing does: any stop is needless and time lost counts against the
policy). Further tags group cases (``crossing``, ``lane``, ``occlusion``, ``condition``…).
A case's scene *condition* (:func:`case_condition`) groups the by-condition table.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from paddysim.scenario.loader import SHIPPED_DIR
from perception.errors import InputError

BENCHMARK_DIR = SHIPPED_DIR / "benchmark"
KINDS = ("hazard", "hazard_free")


@dataclass(frozen=True)
class Case:
    """One case: ``name``, its scenario file ``path``, ``kind`` (one of :data:`KINDS`) and
    its grouping ``tags``."""

    name: str
    path: Path
    kind: str
    tags: tuple[str, ...]
    condition: str = "noon"


def case_condition(data: dict) -> str:
    """The scene condition of a validated scenario's data: its ``conditions.preset``
    (``noon`` without conditions; ``custom`` for conditions without a preset), with
    ``+jitter`` when the camera shakes (a jitter sigma above 0)."""
    cond = data.get("conditions")
    name = "noon" if not cond else str(cond.get("preset") or "custom")
    camera = data.get("camera") or {}
    if (camera.get("jitter_pitch_deg") or 0) > 0 or (camera.get("jitter_roll_deg") or 0) > 0:
        name += "+jitter"
    return name


def versions() -> list[str]:
    """The shipped benchmark versions (folder names), sorted."""
    if not BENCHMARK_DIR.is_dir():
        return []
    return sorted(p.name for p in BENCHMARK_DIR.iterdir() if p.is_dir())


def load_cases(version: str, only: list[str] | None = None) -> list[Case]:
    """The cases of ``version`` (each file loaded and checked through the scenario
    schema), or those named in ``only``, in name order; InputError naming the version,
    case or file at fault."""
    from paddysim.scenario import load_scenario

    folder = BENCHMARK_DIR / version
    if not folder.is_dir():
        raise InputError(f"--version {version!r}: no such benchmark version; the shipped "
                         f"ones are: {', '.join(versions()) or '(none)'}")
    files = {p.stem: p for p in sorted(folder.glob("*.yaml"))}
    names = list(files)
    if only:
        unknown = [n for n in only if n not in files]
        if unknown:
            raise InputError(f"--cases: {', '.join(unknown)} not in benchmark {version}; its "
                             f"cases are: {', '.join(files)}")
        names = [n for n in names if n in set(only)]
    out = []
    for name in names:
        scenario = load_scenario(str(files[name]))
        tags = scenario.tags
        if not tags or tags[0] not in KINDS:
            raise InputError(f"{files[name]}, field tags: a benchmark case's first tag must be "
                             f"one of {', '.join(KINDS)}, got {tags[:1] or 'none'}")
        out.append(Case(name, files[name], tags[0], tuple(tags[1:]),
                        case_condition(scenario.data)))
    return out
