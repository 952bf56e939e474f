"""The declarative settings core: a :class:`Setting` per key, a :class:`Group` per settings
group, and :func:`validate`, the one check of a settings mapping.

Rules (every failure is an :class:`~perception.errors.InputError` of one paragraph naming
where the value came from, the dotted key, the bad value and what is allowed):

- an unknown key is refused, listing the known ones (below a group's ``options`` mapping,
  a plug-in's own settings, any key is allowed);
- ``int`` takes whole numbers only, given as integers: ``2.5``, ``30.0`` (a float, even a
  whole one), ``1e30`` and ``true`` are refused; ``bool`` takes ``true``/``false`` only;
- ``float`` takes integers and floats (not booleans), finite unless ``finite=False``;
- ``minimum``/``maximum`` are inclusive unless ``exclusive_minimum``/``exclusive_maximum``;
- ``None`` only where ``nullable``.

A valid value is returned as it was given (an integer for a float stays an integer), so
that a run records exactly what it was told.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from perception.errors import InputError

KINDS = ("float", "int", "bool", "str", "choice", "size", "pair", "path", "mapping")


@dataclass(frozen=True)
class Setting:
    """One key of a group.

    Attributes:
        kind: ``float``, ``int``, ``bool``, ``str``, ``choice`` (one of ``choices``, or a
            string starting with one of ``prefixes``), ``size`` (a side ``416`` or
            ``"WIDTHxHEIGHT"``, checked further by ``check``), ``pair`` (``[a, b]`` of
            ints), ``path`` (a file name) or ``mapping`` (a nested mapping, checked against
            ``group`` when one is given, otherwise free).
        default: the value when the key is not given.
        doc: one line for the table.
        unit: ``m``, ``s``, ``px``, … (empty: none).
        minimum, maximum: the range (numbers; each item of a ``pair``).
        exclusive_minimum, exclusive_maximum: the range's ends are excluded.
        choices: the allowed values of a ``choice``.
        prefixes: ``choice`` forms such as ``python:`` with the shape shown in ``forms``.
        forms: how the prefixed forms read in messages (``python:MODULE:FACTORY``).
        nullable: ``None`` (YAML ``null``) is allowed.
        finite: NaN and ±inf are refused (numbers).
        group: the schema of a ``mapping``.
        check: a further check ``(value, key) -> None`` raising InputError.
    """

    kind: str
    default: Any = None
    doc: str = ""
    unit: str = ""
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    exclusive_maximum: bool = False
    choices: tuple = ()
    prefixes: tuple[str, ...] = ()
    forms: tuple[str, ...] = ()
    nullable: bool = False
    finite: bool = True
    group: Group | None = None
    check: Callable[[Any, str], None] | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"Setting kind {self.kind!r} is not one of {', '.join(KINDS)}")

    # --- what is allowed, in words --------------------------------------------------
    def range_text(self) -> str:
        """The allowed values in words: ``0 <= x <= 1``, ``yolo | oracle``, …"""
        if self.kind == "choice":
            text = " | ".join([*(str(c) for c in self.choices), *self.forms])
        elif self.kind in ("float", "int", "pair"):
            low = "" if self.minimum is None else \
                f"{_num(self.minimum)} {'<' if self.exclusive_minimum else '<='} "
            high = "" if self.maximum is None else \
                f" {'<' if self.exclusive_maximum else '<='} {_num(self.maximum)}"
            text = f"{low}x{high}" if low or high else ("any" if self.kind != "pair" else "")
            if self.kind == "pair":
                text = f"[a, b] integers{', each ' + text if text else ''}"
        elif self.kind == "bool":
            text = "true | false"
        elif self.kind == "size":
            text = "a side (416) or WIDTHxHEIGHT (640x480)"
        elif self.kind == "mapping":
            text = "a mapping"
        elif self.kind == "path":
            text = "a file path"
        else:
            text = "text"
        return f"{text} | null" if self.nullable else text

    def allowed(self) -> str:
        """What is allowed, for an error message."""
        kind = {"float": "a finite number" if self.finite else "a number",
                "int": "an integer", "bool": "true or false", "str": "text",
                "choice": "one of", "size": "a size", "pair": "a pair",
                "path": "a file path", "mapping": "a mapping"}[self.kind]
        return f"{kind} ({self.range_text()})" if self.kind in ("float", "int") else \
            f"{kind} {self.range_text()}" if self.kind == "choice" else self.range_text()

    # --- the check ------------------------------------------------------------------
    def validate(self, value: Any, key: str, where: str) -> Any:
        """``value`` if it is allowed, else an InputError naming ``where`` and ``key``."""
        if value is None:
            if self.nullable:
                return None
            self._fail(value, key, where)
        kind = self.kind
        if kind == "bool":
            if not isinstance(value, bool):
                self._fail(value, key, where)
        elif kind in ("int", "float"):
            if isinstance(value, bool) or not isinstance(value, int | float) or \
                    (kind == "int" and not isinstance(value, int)):
                self._fail(value, key, where)
            if isinstance(value, float) and self.finite and not math.isfinite(value):
                self._fail(value, key, where)
            self._in_range(value, key, where)
        elif kind == "pair":
            if not isinstance(value, list | tuple) or len(value) != 2 or \
                    not all(isinstance(v, int) and not isinstance(v, bool) for v in value):
                self._fail(value, key, where)
            for v in value:
                self._in_range(v, key, where, whole=value)
        elif kind == "choice":
            if not isinstance(value, str) or not (
                    value in self.choices or any(value.startswith(p) for p in self.prefixes)):
                self._fail(value, key, where)
        elif kind in ("str", "path"):
            if not isinstance(value, str) or (kind == "path" and not value.strip()):
                self._fail(value, key, where)
        elif kind == "size":
            if isinstance(value, bool) or not isinstance(value, int | str):
                self._fail(value, key, where)
        elif kind == "mapping":
            if not isinstance(value, Mapping):
                self._fail(value, key, where)
            if self.group is not None:
                value = validate(self.group, value, where, prefix=key, fill=False)
        if self.check is not None:
            try:
                self.check(value, key)
            except InputError as err:
                raise InputError(f"{where}: {err}") from None
        return value

    def _in_range(self, value: float, key: str, where: str, whole: Any = None) -> None:
        low, high = self.minimum, self.maximum
        if (low is not None and (value < low or (self.exclusive_minimum and value == low))) or \
                (high is not None and (value > high or (self.exclusive_maximum and value == high))):
            self._fail(value if whole is None else whole, key, where)

    def _fail(self, value: Any, key: str, where: str) -> None:
        raise InputError(f"{where}: {key}: {_show(value)} is not allowed; expected "
                         f"{self.allowed()}.")


@dataclass(frozen=True)
class Group:
    """A settings group: its settings in table order, its sub-groups, and whether it has
    an ``options`` mapping (a plug-in's own settings, any key).

    Attributes:
        name: the group's key (``tracker``).
        doc: one line for the table.
        settings: ``name → Setting``.
        groups: nested groups ``name → Group`` (their keys come after the settings).
        options: the group has a free ``options`` mapping (last key, default ``{}``).
        kinds: per-kind overrides, keyed by the value of the group's ``kind`` setting:
            ``kind → {name: Setting}`` (a range that differs for one variant).
        presets: named sets of values ``name → {key: value}`` (``reference``).
    """

    name: str
    doc: str = ""
    settings: Mapping[str, Setting] = field(default_factory=dict)
    groups: Mapping[str, Group] = field(default_factory=dict)
    options: bool = False
    kinds: Mapping[str, Mapping[str, Setting]] = field(default_factory=dict)
    presets: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    def keys(self) -> list[str]:
        """Every key of the group, in order (settings, sub-groups, ``options``)."""
        return [*self.settings, *self.groups, *(["options"] if self.options else [])]

    def setting_for(self, name: str, kind: object = None) -> Setting:
        """The setting ``name`` as it applies to ``kind`` (its override, if any)."""
        override = self.kinds.get(kind, {}) if isinstance(kind, str) else {}
        return override.get(name, self.settings[name])

    def preset(self, name: str, where: str = "--preset") -> dict:
        """The values of preset ``name``; an InputError listing the presets otherwise."""
        if name not in self.presets:
            known = ", ".join(self.presets) or "none"
            raise InputError(f"{where}: {name!r} is not a preset of {self.name} (known: "
                             f"{known}).")
        return dict(self.presets[name])


def defaults(group: Group) -> dict:
    """Every key of ``group`` with its default (a fresh dict, sub-groups nested)."""
    out: dict = {name: _copy(s.default) for name, s in group.settings.items()}
    for name, sub in group.groups.items():
        out[name] = defaults(sub)
    if group.options:
        out["options"] = {}
    return out


def validate(group: Group, values: Mapping | None, where: str = "config",
             base: Mapping | None = None, prefix: str | None = None, fill: bool = True
             ) -> dict:
    """``values`` checked against ``group`` and merged over ``base`` (default: the group's
    defaults; ``fill=False``: nothing, only the given keys come back).

    Args:
        group: the schema.
        values: a (partial) mapping of the group's keys; None = nothing given.
        where: the file or flag the values came from (``--set``, ``scenario.yaml``).
        base: the values to merge over (they are checked too).
        prefix: the dotted name of the group in messages (default ``group.name``).
        fill: fill in the defaults (and check ``base``).

    Returns:
        A new dict, keys in the group's order when filled.

    Raises:
        InputError: naming ``where``, the dotted key, the value and what is allowed.
    """
    prefix = group.name if prefix is None else prefix
    if values is not None and not isinstance(values, Mapping):
        raise InputError(f"{where}: {prefix or 'the settings'} must be a mapping of "
                         f"settings, got {_show(values)}.")
    values = dict(values or {})
    for key in values:
        if key not in group.settings and key not in group.groups and \
                not (group.options and key == "options"):
            place = f" in {prefix} ({prefix}.{key})" if prefix else ""
            raise InputError(f"{where}: unknown setting {key!r}{place}; known: "
                             f"{', '.join(group.keys())}.")
    if fill:
        merged = defaults(group) if base is None else _deep_copy(base)
        for key in group.keys():
            merged.setdefault(key, defaults(group)[key])
    else:
        merged = {}
    kind = values.get("kind", merged.get("kind"))
    for key in group.keys():
        if key not in values and key not in merged:
            continue
        dotted = f"{prefix}.{key}" if prefix else key
        if key in group.groups:
            sub_base = merged.get(key) if fill else None
            given = values.get(key)
            if key not in values:
                merged[key] = validate(group.groups[key], None, where, sub_base, dotted)
            else:
                merged[key] = validate(group.groups[key], given, where, sub_base, dotted, fill)
        elif key == "options":
            given = values.get(key, merged.get(key))
            if not isinstance(given, Mapping):
                raise InputError(f"{where}: {dotted} must be a mapping (a plug-in's own "
                                 f"settings), got {_show(given)}.")
            merged[key] = {**(merged.get(key) or {}), **given} if key in values and fill \
                else dict(given)
        else:
            value = values[key] if key in values else merged[key]
            merged[key] = group.setting_for(key, kind).validate(value, dotted, where)
    return merged


def lookup(group: Group, dotted: str) -> Setting | Group | None:
    """The setting or group that ``dotted`` (below ``group``) names; None below an
    ``options`` mapping or a free ``mapping`` (any key); InputError if there is none."""
    node: Group = group
    keys = dotted.split(".")
    for depth, key in enumerate(keys):
        last = depth == len(keys) - 1
        where = ".".join(keys[:depth]) or node.name
        if key == "options" and node.options:
            return None
        if key in node.groups:
            if last:
                return node.groups[key]
            node = node.groups[key]
            continue
        if key in node.settings:
            setting = node.settings[key]
            if last:
                return setting
            if setting.kind == "mapping":
                if setting.group is None:
                    return None
                node = setting.group
                continue
        raise InputError(f"unknown setting {dotted!r} (known under {where}: "
                         f"{', '.join(node.keys())})")
    return node


def check_dotted(group: Group, config: Mapping, dotted: str, where: str) -> None:
    """Check the value at ``dotted`` in the full ``config`` of ``group`` (a per-kind
    override applies by the value of its group's ``kind``)."""
    keys = dotted.split(".")
    node: Group = group
    values: Any = config
    for depth, key in enumerate(keys):
        last = depth == len(keys) - 1
        if key == "options" and node.options:
            return
        if key in node.groups:
            node, values = node.groups[key], values.get(key, {}) if isinstance(values, Mapping) \
                else {}
            if last:
                validate(node, values, where, prefix=".".join(keys))
            continue
        if key not in node.settings:
            lookup(group, dotted)  # raises, naming the key
            return
        kind = values.get("kind") if isinstance(values, Mapping) else None
        setting = node.setting_for(key, kind)
        value = values.get(key) if isinstance(values, Mapping) else None
        if last:
            setting.validate(value, ".".join(keys), where)
            return
        if setting.kind != "mapping" or setting.group is None:
            return
        node, values = setting.group, value if isinstance(value, Mapping) else {}
        if not isinstance(value, Mapping):
            return


def walk(group: Group, prefix: str = "") -> Iterable[tuple[str, Setting]]:
    """``(dotted key, Setting)`` of every setting below ``group``, in table order."""
    for name, s in group.settings.items():
        yield f"{prefix}{name}", s
    for name, sub in group.groups.items():
        yield from walk(sub, f"{prefix}{name}.")


def _num(v: float) -> str:
    return f"{int(v)}" if float(v).is_integer() and abs(v) < 1e15 else f"{v:g}"


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _copy(value: Any) -> Any:
    return list(value) if isinstance(value, list) else dict(value) \
        if isinstance(value, dict) else value


def _deep_copy(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _deep_copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_deep_copy(v) for v in value]
    return value
