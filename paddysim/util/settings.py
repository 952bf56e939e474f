"""``KEY=VALUE`` settings (``--set``): the one parser of values and assignments.

A value is a YAML scalar — numbers (``30``, ``0.5``, ``1e3``), ``true``/``false``,
``null`` — or else a plain string (``python:pkg.mod:make``). Numbers are read as YAML 1.2
does (``1e3`` is a number, where PyYAML's YAML 1.1 would keep it a string); ``.nan``
and ``.inf`` are numbers too, which the settings schema then refuses where a finite one
belongs.
"""

from __future__ import annotations

from collections.abc import Iterable

from perception.build import set_dotted
from perception.errors import InputError
from perception.settings import Group, check_dotted


def parse_value(text: str):
    """One ``--set`` value (see the module doc), read by the project's YAML loader
    (:class:`perception.yamlio.SafeLoader12`)."""
    import yaml

    from perception.yamlio import SafeLoader12

    try:
        return yaml.load(str(text).strip(), Loader=SafeLoader12)  # noqa: S506 - a safe loader
    except yaml.YAMLError:
        return text


def parse_assignment(text: str, example: str = "tracker.max_age=15") -> tuple[str, str]:
    """``KEY=VALUE`` → (key, raw value); InputError naming the flag otherwise."""
    key, sep, value = str(text).partition("=")
    if not sep or not key.strip():
        raise InputError(f"--set {text!r}: expected KEY=VALUE, e.g. {example}")
    return key.strip(), value


def apply_settings(config: dict, items: Iterable[str], forbidden: Iterable[str] = (),
                   schema: Group | None = None) -> dict:
    """Apply every ``--set KEY=VALUE`` to ``config`` (keys must exist); returns it. With
    ``schema`` (the config's settings schema), each value set is then checked against it
    (after all are applied, so that ``tracker.kind`` picks the ranges of its variant)."""
    blocked = set(forbidden)
    keys: list[str] = []
    for item in items:
        key, value = parse_assignment(item)
        if key in blocked:
            raise InputError(f"--set {key}: use --{key} instead")
        try:
            set_dotted(config, key, parse_value(value))
        except InputError as err:
            raise InputError(f"--set {key}: {err}") from None
        keys.append(key)
    if schema is not None:
        for key in keys:
            check_dotted(schema, config, key, "--set")
    return config


def differing_keys(mine: dict, theirs: dict) -> list[str]:
    """The top-level keys whose values differ between two settings mappings, sorted (a
    key one of them lacks counts): what a refusal to resume names."""
    return sorted(k for k in set(mine) | set(theirs) if mine.get(k) != theirs.get(k))
