"""Scenario families: distributions over a scenario's parameters, one member per seed.

A *family* is a scenario document in which a value may be a **distribution** (a mapping
with one of the keys of :data:`BASES`), any mapping may declare named random variables
under ``vary:``, and a top-level ``family:`` block may hold named ``templates`` and the
``splits`` of its seeds (train / held-out). :meth:`Family.document` resolves it, for one
seed, into a plain scenario document, drawing from ``numpy.random.default_rng(seed)`` in
document order; :meth:`Family.resolve` validates that with the scenario schema
(:mod:`paddysim.scenario.schema`). docs/scenario_families.md states the rules; in short:

- ``{uniform: [low, high]}`` one ``rng.uniform(low, high)``;
- ``{normal: [mean, sigma]}`` one ``rng.normal(mean, sigma)``;
- ``{choice: [v1, v2, ...], weights: [w1, ...]}`` one ``rng.random()`` *u*: the first
  option whose cumulative normalised weight exceeds *u* (equal weights when absent; the
  same rule as ``rng.choice(n, p=weights)``), then the option itself is resolved;
- ``{side: x}`` one ``rng.random()`` *u*: ``+x`` when *u* < 0.5, else ``-x`` (the sign is
  drawn before ``x`` is resolved);
- ``{var: name}`` a variable of an enclosing ``vary:`` (no draw);
- ``{template: name}`` the named template of ``family.templates``, resolved afresh;
- ``{repeat: n, each: value}`` a list of ``n`` values, each resolved afresh (inside a list,
  its items are spliced in).

``uniform``, ``normal``, ``side``, ``var`` and ``choice`` take ``times:`` and ``plus:`` (a
number or a distribution): the value is ``value * times + plus``. Parameters may themselves
be distributions or variables; a distribution resolves its parameters first (in order),
then draws, then ``times``, then ``plus``. A mapping draws its ``vary:`` variables first, in
order, then its other keys in document order.

Every field of a family is checked when it loads (:meth:`Family.from_document`): a bad
distribution is an :class:`~perception.errors.InputError` naming the file, line and field,
like the scenario schema's own messages.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from paddysim.scenario import schema
from perception.errors import InputError
from perception.yamlio import MAX_NODES, dotted_path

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


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


class _Where:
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


class _Checker(_Where):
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
        elif not _is_number(v) or not math.isfinite(v):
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
            if base == "uniform" and all(_is_number(a) for a in arg) and arg[0] > arg[1]:
                self.fail(apath, f"uniform needs low <= high, got {arg}")
            if base == "normal" and _is_number(arg[1]) and arg[1] < 0:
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
                _is_number(x) and math.isfinite(x) and x >= 0 for x in w):
            self.fail(path, f"expected {n} finite numbers 0 or more (one per option), "
                      f"got {w!r}")
        if sum(w) <= 0:
            self.fail(path, "the weights sum to 0; give at least one positive weight")


def _check_family_block(block: Any, where: _Where) -> tuple[int | None, dict, dict]:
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


def _check_template_cycles(templates: dict, where: _Where) -> None:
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


@dataclass(frozen=True, eq=False)
class Family:
    """A checked family document.

    Attributes:
        name: the family's name (its file's stem).
        source: the file the messages name.
        raw: the parsed document (never modified).
        lines: key path → 1-based line of ``raw``.
        modulo: seeds split by ``seed % modulo`` (None: no splits).
        splits: split name → the remainders of its seeds.
        templates: template name → its (unresolved) value.
    """

    name: str
    source: str
    raw: dict
    lines: Lines
    modulo: int | None
    splits: dict
    templates: dict

    @classmethod
    def from_document(cls, raw: Any, lines: Lines, source: str, name: str) -> Family:
        """Check every distribution, variable, template and split of ``raw`` (a parsed
        family document); InputError naming file, line and field on the first problem."""
        where = _Where(source, lines)
        if not isinstance(raw, dict):
            where.fail((), f"expected a mapping of keys, got {type(raw).__name__}")
        modulo, splits, templates = _check_family_block(raw.get("family"), where)
        seed = raw.get("seed", 0)
        if isinstance(seed, float) and seed.is_integer():
            seed = int(seed)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            where.fail(("seed",), f"expected an integer 0 or more (a family's seed is the "
                       f"member a run draws without --seed), got {seed!r}")
        checker = _Checker(source, lines, templates)
        body = {k: v for k, v in raw.items() if k != "family"}
        scope = checker.mapping(body, (), frozenset())
        for tname, value in templates.items():
            checker.value(value, ("family", "templates", tname), scope)
        _check_template_cycles(templates, where)
        return cls(name, source, raw, lines, modulo, splits, templates)

    @property
    def default_seed(self) -> int:
        """The document's ``seed`` (0 when absent): the member drawn without ``--seed``."""
        return int(self.raw.get("seed", 0))

    def document(self, seed: int) -> tuple[dict, Lines]:
        """The plain scenario document of member ``seed`` and its line map (resolved key
        path → the line of the source value it came from); ``seed`` is set to ``seed``."""
        drawer = _Drawer(self, seed)
        body = {k: v for k, v in self.raw.items() if k not in ("family", "seed")}
        plain = drawer.root(body)
        plain["seed"] = int(seed)
        if ("seed",) in self.lines:
            drawer.lines[("seed",)] = self.lines[("seed",)]
        return plain, drawer.lines

    def resolve(self, seed: int) -> dict:
        """Member ``seed``, validated by the scenario schema (every default filled in)."""
        plain, lines = self.document(seed)
        try:
            return schema.validate(plain, self.source, lines)
        except InputError as err:
            raise InputError(f"{err} (in member {seed} of family {self.name})") from None

    def without_actors(self) -> dict:
        """The family's settings with no actors, validated; InputError when a setting
        outside ``actors`` varies (it would have no single value)."""
        body = {k: v for k, v in self.raw.items() if k not in ("family", "actors")}
        if is_family(body):
            raise InputError(f"{self.source}: family {self.name} varies settings outside "
                             "actors; as NAME:SPLIT an env draws only each episode's actors, "
                             "so use it by name (NAME) instead")
        return schema.validate(body, self.source, self.lines)

    # ---- seeds and splits -------------------------------------------------------------
    def check_split(self, split: str) -> None:
        if split not in self.splits:
            have = f"its splits are {', '.join(self.splits)}" if self.splits else \
                "it declares no splits (family.splits)"
            raise InputError(f"{self.source}: family {self.name} has no split {split!r}; "
                             f"{have}")

    def split_of(self, seed: int) -> str | None:
        """The split that holds ``seed`` (None: no splits, or a remainder none lists)."""
        if self.modulo is None:
            return None
        r = seed % self.modulo
        return next((name for name, rems in self.splits.items() if r in rems), None)

    def split_seed(self, seed: int, split: str) -> int:
        """The member of ``split`` that ``seed`` maps to: itself when it belongs, else the
        next seed of the split within the same block of ``modulo`` seeds, wrapping round to
        the block's first one (so ``encounters``' held-out split maps 7 to 5, and its
        training split maps 5 to 6)."""
        self.check_split(split)
        rems = self.splits[split]
        block, r = seed - seed % self.modulo, seed % self.modulo
        if r in rems:
            return seed
        return block + next((x for x in rems if x > r), rems[0])

    def members(self, start: int, count: int, split: str | None = None) -> list[int]:
        """The first ``count`` seeds at or after ``start`` (of ``split`` when given)."""
        if split is None:
            return list(range(start, start + count))
        self.check_split(split)
        out, s = [], start
        while len(out) < count:
            if self.split_of(s) == split:
                out.append(s)
            s += 1
        return out


class _Drawer:
    """One member's draws: walks the document in order with one seeded generator."""

    def __init__(self, family: Family, seed: int) -> None:
        self.family, self.seed = family, seed
        self.rng = np.random.default_rng(seed)
        self.lines: Lines = {}  # resolved key path -> the line of its source value
        self.top: dict[str, Any] = {}  # the top-level variables (what templates see)
        self.nodes = 0
        self.depth = 0

    def fail(self, path: tuple, message: str) -> None:
        _Where(self.family.source, self.family.lines).fail(
            path, message, f" (in member {self.seed} of family {self.family.name})")

    def root(self, body: dict) -> dict:
        return self.mapping(body, (), (), {}, top=True)

    def _mark(self, src: tuple, out: tuple | None) -> None:
        if out is None:
            return
        self.nodes += 1
        if self.nodes > MAX_NODES:
            self.fail(src, f"this member would hold more than {MAX_NODES} values; draw "
                      "fewer repeats")
        probe = src
        while probe and probe not in self.family.lines:
            probe = probe[:-1]
        if probe in self.family.lines:
            self.lines[out] = self.family.lines[probe]

    def value(self, node: Any, src: tuple, out: tuple | None, scope: dict) -> Any:
        self._mark(src, out)
        if not isinstance(node, (dict, list)):
            return node
        self.depth += 1
        if self.depth > MAX_NESTING:  # a template that names itself through a variable
            self.fail(src, f"values nest deeper than {MAX_NESTING} levels (does a template "
                      "name itself?)")
        try:
            if isinstance(node, list):
                return self.sequence(node, src, out, scope)
            base = spec_base(node)
            if base:
                return self.spec(node, base, src, out, scope)
            return self.mapping(node, src, out, scope)
        finally:
            self.depth -= 1

    def mapping(self, node: dict, src: tuple, out: tuple | None, scope: dict,
                top: bool = False) -> dict:
        if "vary" in node:
            scope = dict(scope)
            for name, spec in (node["vary"] or {}).items():
                scope[name] = self.value(spec, src + ("vary", name), None, scope)
                if top:
                    self.top = scope
        result = {}
        for key, v in node.items():
            if key != "vary":
                result[key] = self.value(v, src + (key,), _sub(out, key), scope)
        return result

    def sequence(self, node: list, src: tuple, out: tuple | None, scope: dict) -> list:
        result: list = []
        for i, item in enumerate(node):
            if spec_base(item) == "repeat":  # its items are spliced in
                for _ in range(self.count(item, src + (i,), scope)):
                    result.append(self.value(item["each"], src + (i, "each"),
                                             _sub(out, len(result)), scope))
            else:
                result.append(self.value(item, src + (i,), _sub(out, len(result)), scope))
        return result

    def number(self, v: Any, src: tuple, what: str) -> float | int:
        if not _is_number(v) or not math.isfinite(v):
            self.fail(src, f"{what}: expected a finite number, got {v!r}")
        return v

    def count(self, node: dict, src: tuple, scope: dict) -> int:
        n = self.value(node["repeat"], src + ("repeat",), None, scope)
        if isinstance(n, float) and n.is_integer():
            n = int(n)
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= MAX_REPEAT:
            self.fail(src + ("repeat",), f"expected a count 0..{MAX_REPEAT}, got {n!r}")
        return n

    def pick(self, weights: list | None, n: int) -> int:
        """One ``rng.random()`` → an option index, as ``rng.choice(n, p=weights)`` picks."""
        w = np.ones(n) if weights is None else np.asarray(weights, dtype=np.float64)
        cdf = np.cumsum(w)
        cdf /= cdf[-1]
        return min(int(np.searchsorted(cdf, self.rng.random(), side="right")), n - 1)

    def spec(self, node: dict, base: str, src: tuple, out: tuple | None, scope: dict) -> Any:
        arg, asrc = node[base], src + (base,)
        if base in ("uniform", "normal"):
            a, b = (self.number(self.value(x, asrc + (i,), None, scope), asrc + (i,), base)
                    for i, x in enumerate(arg))
            if base == "uniform":
                if a > b:
                    self.fail(asrc, f"uniform needs low <= high, got [{a}, {b}]")
                v: Any = float(self.rng.uniform(a, b))
            else:
                if b < 0:
                    self.fail(asrc + (1,), f"sigma must be 0 or more, got {b}")
                v = float(self.rng.normal(a, b))
        elif base == "side":
            sign = 1.0 if self.rng.random() < 0.5 else -1.0
            v = sign * self.number(self.value(arg, asrc, None, scope), asrc, "side")
        elif base == "var":
            if arg not in scope:
                self.fail(asrc, f"no variable {arg!r} here")
            v = copy.deepcopy(scope[arg])
        elif base == "choice":
            k = self.pick(node.get("weights"), len(arg))
            v = self.value(arg[k], asrc + (k,), out, scope)
        elif base == "template":
            name = self.value(arg, asrc, None, scope)
            if not isinstance(name, str) or name not in self.family.templates:
                self.fail(asrc, f"no template {name!r} (family.templates holds: "
                          f"{', '.join(self.family.templates) or 'none'})")
            v = self.value(self.family.templates[name], ("family", "templates", name), out,
                           self.top)
        else:  # repeat
            v = [self.value(node["each"], src + ("each",), _sub(out, i), scope)
                 for i in range(self.count(node, src, scope))]
        for key in ("times", "plus"):
            if key in node:
                ksrc = src + (key,)
                x = self.number(self.value(node[key], ksrc, None, scope), ksrc, key)
                v = self.number(v, src, f"{key} acts on a number")
                v = v * x if key == "times" else v + x
        return v


def _sub(out: tuple | None, key: Any) -> tuple | None:
    return None if out is None else out + (key,)
