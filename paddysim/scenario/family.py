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
from dataclasses import dataclass
from typing import Any

import numpy as np

from paddysim.scenario import schema
from paddysim.scenario.family_spec import (
    BASES,
    MAX_NESTING,
    MAX_REPEAT,
    MODIFIERS,
    Checker,
    Lines,
    Where,
    check_family_block,
    check_template_cycles,
    is_family,
    is_number,
    spec_base,
)
from perception.errors import InputError
from perception.yamlio import MAX_NODES

__all__ = ["BASES", "MODIFIERS", "Family", "is_family", "spec_base"]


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
        where = Where(source, lines)
        if not isinstance(raw, dict):
            where.fail((), f"expected a mapping of keys, got {type(raw).__name__}")
        modulo, splits, templates = check_family_block(raw.get("family"), where)
        seed = raw.get("seed", 0)
        if isinstance(seed, float) and seed.is_integer():
            seed = int(seed)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            where.fail(("seed",), f"expected an integer 0 or more (a family's seed is the "
                       f"member a run draws without --seed), got {seed!r}")
        checker = Checker(source, lines, templates)
        body = {k: v for k, v in raw.items() if k != "family"}
        scope = checker.mapping(body, (), frozenset())
        for tname, value in templates.items():
            checker.value(value, ("family", "templates", tname), scope)
        check_template_cycles(templates, where)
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
        Where(self.family.source, self.family.lines).fail(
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
        if not is_number(v) or not math.isfinite(v):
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
