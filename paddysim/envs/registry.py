"""Types keyed by a setting's value (highway-env's factories): the one look-up that the
observation and action registries share."""

from __future__ import annotations

from typing import TypeVar

from perception.errors import InputError

T = TypeVar("T")


def registered(registry: dict[str, type[T]], setting: str, value: object) -> type[T]:
    """``registry[value]``; an InputError naming ``setting`` and the known values when
    ``value`` is not a key (or not hashable)."""
    try:
        return registry[value]  # type: ignore[index]
    except (KeyError, TypeError):
        raise InputError(f"PaddyAvoid config: {setting} {value!r} is not one of "
                         f"{', '.join(registry)}") from None
