"""The one YAML reader of both packages: safe, YAML 1.2 floats, bounded in size and shape.

:func:`parse_yaml` turns YAML text into plain Python values (``yaml.SafeLoader``'s: dicts,
lists, str, int, float, bool, None, dates) plus a map from each key path to its 1-based line,
so that a validator can name the line of a bad field. :func:`read_yaml` reads a file first.

What it refuses, each as one :class:`perception.errors.InputError` naming the file (and the
line where there is one):

- a file over :data:`MAX_BYTES` bytes, or not UTF-8;
- invalid YAML, tags beyond the safe ones (``!!python/...``), unhashable or non-scalar keys,
  an integer too long to convert, a key that appears twice in one mapping;
- nesting deeper than :data:`MAX_DEPTH` levels (checked while composing, so 10,000 ``[`` fail
  at once instead of exhausting the interpreter's recursion);
- aliases that expand the document past :data:`MAX_NODES` nodes (a "billion laughs" bomb is
  refused from its compact node graph, before anything walks the expanded tree), and an
  alias inside the very node it names (a document that contains itself).

Numbers follow YAML 1.2: ``1e3``, ``-2E-4`` and ``.5e1`` are floats (YAML 1.1, and so PyYAML
alone, wants a dot and a signed exponent and keeps ``1e3`` a string).
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import yaml

from perception.errors import InputError

MAX_BYTES = 1 << 20  # 1 MiB: a scenario or dataset description is a few kB
MAX_DEPTH = 64  # levels of nested mappings and sequences
MAX_NODES = 100_000  # nodes of the document with every alias expanded

Lines = dict[tuple, int]


class _DepthLimit(yaml.YAMLError):
    """Raised by the composer when the document nests past its loader's ``max_depth``."""

    def __init__(self, line: int) -> None:
        super().__init__(f"nested deeper than {MAX_DEPTH} levels")
        self.line = line


class SafeLoader12(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2 floats and a nesting limit (:data:`MAX_DEPTH`)."""

    max_depth = MAX_DEPTH

    def compose_node(self, parent: Any, index: Any) -> Any:
        depth = getattr(self, "_depth", 0) + 1
        if depth > self.max_depth:
            raise _DepthLimit(self.peek_event().start_mark.line + 1)
        self._depth = depth
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth = depth - 1


SafeLoader12.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)$"),
    list("-+0123456789."))


def dotted_path(path: tuple) -> str:
    """A key path as the messages write it: ``actors[0].script[2].walk_to``."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    return []


def _check_expansion(root: yaml.Node, source: str, max_nodes: int) -> None:
    """Refuse a node graph whose expanded tree exceeds ``max_nodes`` or holds a cycle.

    Iterative post-order over the distinct nodes, each sized once: the work is the size of
    the compact graph, whatever the aliases expand to.
    """
    size: dict[int, int] = {}
    active: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            active.discard(key)
            total = 1 + sum(size[id(c)] for c in _children(node))
            if total > max_nodes:
                raise InputError(
                    f"{source}, line {node.start_mark.line + 1}: aliases expand this document "
                    f"past {max_nodes} nodes (an alias bomb?); write the values out or use "
                    "fewer aliases.")
            size[key] = total
            continue
        if key in size:
            continue
        if key in active:
            raise InputError(f"{source}, line {node.start_mark.line + 1}: an alias refers to "
                             "a node that contains it; a document may not contain itself.")
        active.add(key)
        stack.append((node, True))
        stack.extend((c, False) for c in reversed(_children(node)) if id(c) not in size)


def _line_map(root: yaml.Node, source: str) -> Lines:
    """Path → 1-based line of every key and item; refuses duplicate and non-scalar keys."""
    lines: Lines = {}
    stack: list[tuple[yaml.Node, tuple]] = [(root, ())]
    while stack:
        node, path = stack.pop()
        lines[path] = node.start_mark.line + 1
        if isinstance(node, yaml.MappingNode):
            seen: set[str] = set()
            for key_node, value_node in node.value:
                if not isinstance(key_node, yaml.ScalarNode):
                    raise InputError(f"{source}, line {key_node.start_mark.line + 1}, field "
                                     f"{dotted_path(path) or '(top level)'}: a key must be a "
                                     "plain value, not a list or a mapping")
                key = key_node.value
                if key in seen:
                    raise InputError(f"{source}, line {key_node.start_mark.line + 1}, field "
                                     f"{dotted_path(path + (key,))}: the key appears twice")
                seen.add(key)
                lines[path + (key,)] = key_node.start_mark.line + 1
                stack.append((value_node, path + (key,)))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((item, path + (i,)) for i, item in enumerate(node.value))
    return lines


def _yaml_problem(source: str, err: yaml.YAMLError) -> InputError:
    if isinstance(err, _DepthLimit):
        return InputError(f"{source}, line {err.line}: not valid here: {err}; flatten the "
                          "document.")
    mark = getattr(err, "problem_mark", None)
    line = f", line {mark.line + 1}" if mark is not None else ""
    problem = getattr(err, "problem", None) or str(err).splitlines()[0]
    return InputError(f"{source}{line}: not valid YAML ({problem})")


def parse_yaml(text: str, source: str, max_nodes: int = MAX_NODES) -> tuple[Any, Lines]:
    """YAML text → (the value, path → line).

    Args:
        text: the document (one document; an empty one reads as ``None``).
        source: the file name (or flag) the messages name.
        max_nodes: the most nodes the document may hold with its aliases expanded.

    Returns:
        The parsed value and a map from key paths (tuples of keys and list indices; ``()``
        the top) to 1-based line numbers.
    """
    loader = SafeLoader12(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None, {}
        _check_expansion(node, source, max_nodes)
        lines = _line_map(node, source)
        value = loader.construct_document(node)
    except yaml.YAMLError as err:
        raise _yaml_problem(source, err) from None
    except RecursionError:
        raise InputError(f"{source}: not valid here: nested too deeply; flatten the "
                         "document.") from None
    except ValueError as err:  # e.g. an integer of more digits than int() converts
        raise InputError(f"{source}: not valid YAML ({str(err).splitlines()[0]})") from None
    finally:
        loader.dispose()
    return value, lines


def read_text_checked(path: str | os.PathLike, what: str, max_bytes: int) -> str:
    """The UTF-8 text of a file of at most ``max_bytes`` bytes (InputError otherwise)."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if not path.is_file():
            raise InputError(f"{path}: not a file (a {what} file was expected).")
        if size > max_bytes:
            raise InputError(f"{path}: {size} bytes; a {what} file may hold at most "
                             f"{max_bytes} bytes.")
        data = path.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{path}: no such {what} file.") from None
    except OSError as err:
        raise InputError(f"{path}: cannot read this {what} file ({err.strerror}).") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data[: err.start].count(b"\n") + 1
        raise InputError(f"{path}, line {line}: byte {data[err.start]:#04x} at offset "
                         f"{err.start} is not UTF-8; a {what} file must be UTF-8 text.") from None


def read_yaml(path: str | os.PathLike, what: str = "YAML",
              max_bytes: int = MAX_BYTES) -> tuple[Any, Lines]:
    """Read and parse a YAML file (see :func:`parse_yaml`); ``what`` names its kind in
    messages (``"scenario"``, ``"dataset description"``)."""
    return parse_yaml(read_text_checked(path, what, max_bytes), str(path))
