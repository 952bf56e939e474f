"""The family spec language, checked: which keys a distribution may hold, and the
checker that refuses a bad family document (file, line and field) before any draw. The
rules are :mod:`paddysim.scenario.family`'s docstring; the draws are its ``_Drawer``."""

from __future__ import annotations

import math
import re
from typing import Any

from perception.errors import InputError
from perception.yamlio import dotted_path

BASES = ("uniform", "normal", "choice", "side", "var", "template", "repeat")
_ARITHMETIC = frozenset({"times", "plus"})
EXTRA_KEYS = {"uniform": _ARITHMETIC, "normal": _ARITHMETIC, "side": _ARITHMETIC,
              "var": _ARITHMETIC, "choice": _ARITHMETIC | {"weights"},
              "template": frozenset(), "repeat": frozenset({"each"})}
MODIFIERS = frozenset({"weights", "times", "plus", "each"})
FAMILY_KEYS = ("modulo", "splits", "templates")
MAX_REPEAT = 1000  # items of one repeat
MAX_MODULO = 1_000_000
MAX_NESTING = 100  # levels of values within values while drawing
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")

Lines = dict[tuple, int]


def spec_base(node: Any) -> str | None:
    """The distribution key of ``node`` (``"uniform"`` …), ``""`` for a mapping that holds
    only modifiers (``times``, ``weights`` …), None for anything that is not a
    distribution."""
    if not isinstance(node, dict):
        return None
    bases = [k for k in node if k in BASES]
    if bases:
        return bases[0]
    return "" if any(k in MODIFIERS for k in node) else None


def is_family(raw: Any) -> bool:
    """Whether a parsed scenario document is a family: a top-level ``family:`` or
    ``vary:`` key, or a distribution or a ``vary:`` anywhere in it."""
    if not isinstance(raw, dict):
        return False
    todo = [raw]
    while todo:
        node = todo.pop()
        if isinstance(node, dict):
            if "vary" in node or "family" in node or spec_base(node) is not None:
                return True
            todo.extend(node.values())
        elif isinstance(node, list):
            todo.extend(node)
    return False


def is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


class Where:
    """File / line / field messages over one document's line map."""

    def __init__(self, source: str, lines: Lines) -> None:
        self.source, self.lines = source, lines

    def fail(self, path: tuple, message: str, suffix: str = "") -> None:
        line, probe = None, path
        while line is None and probe:
            line = self.lines.get(probe)
            probe = probe[:-1]
        where = f"{self.source}, line {line}" if line else self.source
        raise InputError(f"{where}, field {dotted_path(path) or '(top level)'}: {message}"
                         f"{suffix}")


class Checker(Where):
    """The static checks of a family document: every distribution's shape, every variable
    and template it names, the ``family:`` block (one pass, no draws)."""

    def __init__(self, source: str, lines: Lines, templates: dict) -> None:
        super().__init__(source, lines)
        self.templates = templates

    def value(self, node: Any, path: tuple, scope: frozenset) -> None:
        if isinstance(node, dict):
            base = spec_base(node)
            if base is None:
                self.mapping(node, path, scope)
            else:
                self.spec(node, base, path, scope)
        elif isinstance(node, list):
            for i, item in enumerate(node):
                self.value(item, path + (i,), scope)

    def mapping(self, node: dict, path: tuple, scope: frozenset) -> frozenset:
        """Checks a plain mapping; returns the scope its keys see (``vary`` names added)."""
        if "vary" in node:
            block = node["vary"]
            if block is None:
                block = {}
            if not isinstance(block, dict):
                self.fail(path + ("vary",), "expected a mapping of variable names to "
                          f"values or distributions, got {type(block).__name__}")
            for name, spec in block.items():
                if not isinstance(name, str) or not _NAME.match(name):
                    self.fail(path + ("vary", name), f"a variable name is a word of letters, "
                              f"digits and _ (not starting with a digit), got {name!r}")
                self.value(spec, path + ("vary", name), scope)
                scope = scope | {name}
        for key, v in node.items():
            if key != "vary":
                self.value(v, path + (key,), scope)
        return scope

    def number_or_spec(self, v: Any, path: tuple, scope: frozenset, what: str) -> None:
        if isinstance(v, (dict, list)) and spec_base(v) is not None:
            self.value(v, path, scope)
        elif not is_number(v) or not math.isfinite(v):
            self.fail(path, f"{what}: expected a finite number or a distribution, got {v!r}")

    def spec(self, node: dict, base: str, path: tuple, scope: frozenset) -> None:
        if base == "":
            self.fail(path, f"{', '.join(k for k in node if k in MODIFIERS)} without a "
                      f"distribution: give one of {', '.join(BASES)}")
        bases = [k for k in node if k in BASES]
        if len(bases) > 1:
            self.fail(path, f"a distribution takes one of {', '.join(BASES)}; got "
                      f"{', '.join(bases)}")
        for key in node:
            if key != base and key not in EXTRA_KEYS[base]:
                allowed = ", ".join(sorted(EXTRA_KEYS[base])) or "nothing else"
                self.fail(path + (key,), f"unknown key {key!r} beside {base} (it takes "
                          f"{allowed})")
        arg, apath = node[base], path + (base,)
        if base in ("uniform", "normal"):
            names = ("low", "high") if base == "uniform" else ("mean", "sigma")
            if not isinstance(arg, list) or len(arg) != 2:
                self.fail(apath, f"expected [{', '.join(names)}], got {arg!r}")
            for i, (a, name) in enumerate(zip(arg, names, strict=True)):
                self.number_or_spec(a, apath + (i,), scope, name)
            if base == "uniform" and all(is_number(a) for a in arg) and arg[0] > arg[1]:
                self.fail(apath, f"uniform needs low <= high, got {arg}")
            if base == "normal" and is_number(arg[1]) and arg[1] < 0:
                self.fail(apath + (1,), f"sigma must be 0 or more, got {arg[1]}")
        elif base == "side":
            self.number_or_spec(arg, apath, scope, "side")
        elif base == "var":
            if not isinstance(arg, str) or arg not in scope:
                known = ", ".join(sorted(scope)) or "none"
                self.fail(apath, f"no variable {arg!r} here (the variables in scope: {known}"
                          "; declare it under vary: in this mapping or one around it, before "
                          "its use)")
        elif base == "choice":
            if not isinstance(arg, list) or not arg:
                self.fail(apath, f"expected a non-empty list of options, got {arg!r}")
            for i, option in enumerate(arg):
                self.value(option, apath + (i,), scope)
            if "weights" in node:
                self.weights(node["weights"], len(arg), path + ("weights",))
        elif base == "template":
            names: list = [arg]
            if isinstance(arg, dict) and spec_base(arg):
                self.value(arg, apath, scope)
                names = arg["choice"] if spec_base(arg) == "choice" else []
            for name in names:
                if not isinstance(name, str) or name not in self.templates:
                    known = ", ".join(self.templates) or "none"
                    self.fail(apath, f"no template {name!r} (family.templates holds: {known})")
        elif base == "repeat":
            if "each" not in node:
                self.fail(path, "repeat needs each: the value to repeat")
            if isinstance(arg, dict):
                self.value(arg, apath, scope)
            elif isinstance(arg, bool) or not isinstance(arg, int) or not \
                    0 <= arg <= MAX_REPEAT:
                self.fail(apath, f"expected a count 0..{MAX_REPEAT} or a distribution of "
                          f"counts, got {arg!r}")
            self.value(node["each"], path + ("each",), scope)
        for key in ("times", "plus"):
            if key in node:
                self.number_or_spec(node[key], path + (key,), scope, key)

    def weights(self, w: Any, n: int, path: tuple) -> None:
        if not isinstance(w, list) or len(w) != n or not all(
                is_number(x) and math.isfinite(x) and x >= 0 for x in w):
            self.fail(path, f"expected {n} finite numbers 0 or more (one per option), "
                      f"got {w!r}")
        if sum(w) <= 0:
            self.fail(path, "the weights sum to 0; give at least one positive weight")


def check_family_block(block: Any, where: Where) -> tuple[int | None, dict, dict]:
    """``family:`` → (modulo, splits name → remainders, templates name → value)."""
    path = ("family",)
    if block is None:
        block = {}
    if not isinstance(block, dict):
        where.fail(path, f"expected a mapping (keys {', '.join(FAMILY_KEYS)}), got "
                   f"{type(block).__name__}")
    for key in block:
        if key not in FAMILY_KEYS:
            where.fail(path + (key,), f"unknown key {key!r} (known keys: "
                       f"{', '.join(FAMILY_KEYS)})")
    templates = block.get("templates") or {}
    if not isinstance(templates, dict):
        where.fail(path + ("templates",), "expected a mapping of template names to values")
    for name in templates:
        if not isinstance(name, str) or not _NAME.match(name):
            where.fail(path + ("templates", name), "a template name is a word of letters, "
                       f"digits and _, got {name!r}")
    splits_raw = block.get("splits")
    modulo = block.get("modulo")
    if splits_raw is None:
        if modulo is not None:
            where.fail(path + ("modulo",), "modulo without splits: give splits too")
        return None, {}, templates
    if isinstance(modulo, bool) or not isinstance(modulo, int) or not \
            1 <= modulo <= MAX_MODULO:
        where.fail(path + ("modulo",), f"splits need modulo: an integer 1..{MAX_MODULO} "
                   f"(a seed s belongs to the split that lists s % modulo), got {modulo!r}")
    if not isinstance(splits_raw, dict) or not splits_raw:
        where.fail(path + ("splits",), "expected a mapping of split names to lists of "
                   "remainders, such as {train: [1, 2, 3, 4], heldout: [0]}")
    splits: dict[str, tuple[int, ...]] = {}
    owner: dict[int, str] = {}
    for name, rems in splits_raw.items():
        p = path + ("splits", name)
        if not isinstance(name, str) or not _NAME.match(name):
            where.fail(p, f"a split name is a word of letters, digits and _, got {name!r}")
        if not isinstance(rems, list) or not rems or not all(
                isinstance(r, int) and not isinstance(r, bool) and 0 <= r < modulo
                for r in rems):
            where.fail(p, f"expected a non-empty list of remainders 0..{modulo - 1}, got "
                       f"{rems!r}")
        for r in rems:
            if r in owner:
                where.fail(p, f"remainder {r} is listed twice ({owner[r]} and {name}); the "
                           "splits must not share seeds")
            owner[r] = name
        splits[name] = tuple(sorted(rems))
    return modulo, splits, templates


def _named_templates(node: Any) -> set[str]:
    """The template names ``node`` refers to literally (``{template: a}``, or a choice of
    names)."""
    names: set[str] = set()
    todo = [node]
    while todo:
        n = todo.pop()
        if isinstance(n, dict):
            arg = n.get("template") if spec_base(n) == "template" else None
            if isinstance(arg, str):
                names.add(arg)
            elif spec_base(arg) == "choice":
                names.update(x for x in arg["choice"] if isinstance(x, str))
            todo.extend(n.values())
        elif isinstance(n, list):
            todo.extend(n)
    return names


def check_template_cycles(templates: dict, where: Where) -> None:
    """A template that reaches itself through templates it names would never end."""
    uses = {name: _named_templates(value) for name, value in templates.items()}
    for start in templates:
        seen, todo = set(), list(uses[start])
        while todo:
            name = todo.pop()
            if name == start:
                where.fail(("family", "templates", start), f"template {start!r} names itself "
                           "(directly or through other templates): it would never end")
            if name not in seen and name in uses:
                seen.add(name)
                todo.extend(uses[name])
