"""Plug-ins: ``python:MODULE_OR_FILE.py:FACTORY`` → the object ``FACTORY(config)`` returns.

``MODULE_OR_FILE`` is an importable module (``my_pkg.detectors``) or the path of a ``.py``
file (loaded under a private module name, so two files of the same name do not clash).
``FACTORY(config: dict)`` is called with the settings of its group (``detector.*``,
``tracker.*`` or ``encoder.*``) and must return an object with the group's method
(``detect``, ``update`` or ``encode``). A plug-in may declare the schema of its
``options`` (``OPTIONS``, beside the factory: a mapping ``name -> Setting`` or a
:class:`~perception.settings.Group`); they are checked right after the import, with its
defaults filled in. :func:`plugin_record` is what a run records of a plug-in (its name,
the fingerprint of its file, its checked options). Every failure (no such module or file,
an import that raises, no such factory, a factory that raises or returns the wrong thing)
is an :class:`~perception.errors.InputError` that names the spec and the setting it came
from.
See ``docs/plugins.md``.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from collections.abc import Callable, Mapping
from pathlib import Path

from perception.errors import InputError
from perception.settings.core import Group, Setting, validate

PREFIX = "python:"
ONNX_PREFIX = "onnx:"  # an ONNX detector file: recorded like a plug-in


def is_plugin(kind: object) -> bool:
    """Whether a ``*.kind`` setting names a Python plug-in."""
    return isinstance(kind, str) and kind.startswith(PREFIX)


def split_spec(spec: str, where: str) -> tuple[str, str]:
    """``python:MODULE_OR_FILE.py:FACTORY`` → (module or file, factory name)."""
    body = spec[len(PREFIX):] if spec.startswith(PREFIX) else spec
    target, sep, factory = body.rpartition(":")
    if not sep or not target or not factory.isidentifier():
        raise InputError(f"{where}: {spec!r} is not a plug-in spec; expected "
                         "python:MODULE_OR_FILE.py:FACTORY, e.g. python:my_pkg.dets:make or "
                         "python:./my_detector.py:make")
    return target, factory


def _import(target: str, spec: str, where: str):
    if target.endswith(".py"):
        path = Path(target).expanduser().resolve()
        if not path.is_file():
            raise InputError(f"{where}: {spec!r}: no such file {path}")
        name = f"_paddysim_plugin_{hashlib.sha1(str(path).encode()).hexdigest()[:12]}"
        if name in sys.modules:
            return sys.modules[name]
        loader_spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(loader_spec)  # type: ignore[arg-type]
        sys.modules[name] = module
        try:
            loader_spec.loader.exec_module(module)  # type: ignore[union-attr]
        except BaseException:
            sys.modules.pop(name, None)
            raise
        return module
    return importlib.import_module(target)


def load_factory(spec: str, where: str) -> Callable[[dict], object]:
    """The factory a spec names (see the module doc); ``where`` names the setting."""
    target, factory = split_spec(spec, where)
    try:
        module = _import(target, spec, where)
    except InputError:
        raise
    except ModuleNotFoundError as err:
        raise InputError(f"{where}: {spec!r}: cannot import {target!r} ({err}); install the "
                         "plug-in's package or give the path of its .py file") from None
    except Exception as err:  # noqa: BLE001 - the plug-in's own code failed on import
        raise InputError(f"{where}: {spec!r}: importing {target!r} failed: "
                         f"{type(err).__name__}: {err}") from None
    fn = getattr(module, factory, None)
    if not callable(fn):
        raise InputError(f"{where}: {spec!r}: {target!r} has no callable {factory!r}")
    return fn


def options_schema(factory: Callable) -> Group | None:
    """The schema a plug-in declares for its ``options``: an ``OPTIONS`` attribute of the
    factory, else of its module — a :class:`~perception.settings.Group` or a mapping
    ``name -> Setting``; None when it declares none (any key is passed on)."""
    declared = getattr(factory, "OPTIONS", None)
    if declared is None:
        declared = getattr(sys.modules.get(getattr(factory, "__module__", ""), None),
                           "OPTIONS", None)
    if declared is None or isinstance(declared, Group):
        return declared
    if isinstance(declared, Mapping) and all(isinstance(v, Setting) for v in declared.values()):
        return Group("options", "a plug-in's own settings", dict(declared))
    raise InputError(f"OPTIONS of {getattr(factory, '__qualname__', factory)!r}: must be a "
                     "perception.settings.Group or a mapping of name -> "
                     f"perception.settings.Setting, got {type(declared).__name__}")


def check_options(spec: str, factory: Callable, config: dict, where: str) -> dict:
    """``config`` with its ``options`` checked against the plug-in's declared schema (and
    its defaults filled in); unchanged when the plug-in declares none."""
    schema = options_schema(factory)
    if schema is None:
        return config
    group = where.split(".")[0]
    options = validate(schema, config.get("options") or {}, f"{where} {spec!r}",
                       prefix=f"{group}.options")
    return {**config, "options": options}


def build_plugin(spec: str, config: dict, where: str, method: str) -> object:
    """``FACTORY(config)`` for ``spec``, checked to have a callable ``method``; the
    ``options`` are checked against the plug-in's ``OPTIONS`` right after the import."""
    factory = load_factory(spec, where)
    config = check_options(spec, factory, config, where)
    try:
        obj = factory(dict(config))
    except InputError:
        raise
    except Exception as err:  # noqa: BLE001 - the plug-in's own code failed
        raise InputError(f"{where}: {spec!r}: the factory raised "
                         f"{type(err).__name__}: {err}") from None
    if not callable(getattr(obj, method, None)):
        raise InputError(f"{where}: {spec!r}: the factory returned {type(obj).__name__}, "
                         f"which has no {method}() method (see docs/plugins.md)")
    return obj


def plugin_name(spec: str) -> str:
    """A short name for reports: ``python:pkg.mod:make`` → ``pkg.mod:make``."""
    return spec[len(PREFIX):] if spec.startswith(PREFIX) else spec


def fingerprint(path: str | Path) -> str:
    """The first 16 hex digits of the sha256 of a file's bytes: which plug-in file (or ONNX
    model) a run used, whatever its path; equal bytes, equal fingerprint."""
    from perception.fileio import file_sha256

    return file_sha256(path)[:16]


def _module_file(target: str) -> Path | None:
    """The file of an imported plug-in module (``target`` as in the spec)."""
    if target.endswith(".py"):
        return Path(target).expanduser().resolve()
    origin = getattr(sys.modules.get(target), "__file__", None)
    return Path(origin).resolve() if origin else None


def plugin_record(spec: str, config: dict, where: str) -> dict:
    """What a run records of the plug-in ``spec`` (``python:…`` or ``onnx:FILE``) given
    its group's settings ``config`` (``where``: the setting, e.g. ``detector.kind``):

    - ``spec``: as given;
    - ``name``: the module or file name and the factory (``my_det.py:make``,
      ``pkg.dets:make``), or the ONNX file's name: the same on every machine;
    - ``file``: the resolved path of the module file or ONNX model (None if unknown);
    - ``sha256``: :func:`fingerprint` of that file (None if unknown);
    - ``options`` (Python plug-ins): the ``options`` the factory gets, checked against its
      ``OPTIONS`` with the defaults filled in.

    A Python plug-in is imported (once per process, as when it is built), so a plug-in that
    does not load, or options that do not fit its ``OPTIONS``, are the InputError the build
    would raise."""
    if spec.startswith(ONNX_PREFIX):
        path = Path(spec[len(ONNX_PREFIX):]).expanduser().resolve()
        return {"spec": spec, "name": path.name, "file": str(path),
                "sha256": fingerprint(path) if path.is_file() else None}
    target, factory_name = split_spec(spec, where)
    factory = load_factory(spec, where)
    options = check_options(spec, factory, config, where).get("options") or {}
    file = _module_file(target)
    shown = Path(target).name if target.endswith(".py") else target
    return {"spec": spec, "name": f"{shown}:{factory_name}",
            "file": str(file) if file is not None else None,
            "sha256": fingerprint(file) if file is not None and file.is_file() else None,
            "options": options}


def with_plugin_record(group: str, config: dict) -> dict:
    """A JSON copy of the ``group`` settings ``config`` (``detector``, ``encoder``,
    ``tracker``) with ``plugin`` (:func:`plugin_record`) added when its kind is a plug-in
    (``python:…``, or ``onnx:FILE`` for the detector)."""
    import json

    out = json.loads(json.dumps(config, default=str))
    kind = out.get("kind")
    onnx = group == "detector" and isinstance(kind, str) and kind.startswith(ONNX_PREFIX)
    if is_plugin(kind) or onnx:
        out["plugin"] = json.loads(json.dumps(plugin_record(kind, config, f"{group}.kind"),
                                              default=str))
    return out


def stack_label(record: dict) -> str:
    """One text for a plug-in record, to group runs by: ``name@sha256`` (the file's
    fingerprint, so an edited file is another stack)."""
    sha = record.get("sha256")
    return f"{record.get('name', '')}@{sha}" if sha else str(record.get("name", ""))
