"""Exported ONNX models kept on disk between processes, so that a run, each env of a
vector env, or each sweep worker under ``runtime: onnxruntime`` does not pay the export
(about 2.5 s for the lite detector on one core) again.

The folder is ``$PERCEPTION_CACHE`` when set (``off`` turns the cache off), else
``$XDG_CACHE_HOME/perception/onnx`` or ``~/.cache/perception/onnx``. A model's name is a
hash of the weights file's bytes, what was exported from it (kind, input size), and the
versions of torch and onnx that export it, so a changed file or library never reads a
stale model. A folder that cannot be written is skipped: the export then happens in each
process, as without a cache.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

CACHE_ENV = "PERCEPTION_CACHE"


def cache_dir() -> Path | None:
    """The cache folder, or None when ``$PERCEPTION_CACHE`` is ``off``."""
    value = os.environ.get(CACHE_ENV)
    if value:
        return None if value.strip().lower() == "off" else Path(value)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "perception" / "onnx"


def _version(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "none"


def cache_key(weights: Path, what: tuple) -> str:
    """Hex name of the model exported from ``weights`` as ``what``."""
    from perception.fileio import file_sha256

    key = repr((file_sha256(weights), what, _version("torch"), _version("onnx")))
    return hashlib.sha256(key.encode()).hexdigest()[:32]


def exported_bytes(weights: Path, what: tuple, export: Callable[[Path], object],
                   scratch: Path) -> bytes:
    """The ONNX bytes of ``weights`` exported as ``what``: from the cache, or made by
    ``export(scratch)`` and then kept in the cache."""
    folder = cache_dir()
    cached = None if folder is None else folder / f"{cache_key(weights, what)}.onnx"
    if cached is not None and cached.is_file():
        try:
            return cached.read_bytes()
        except OSError:
            pass
    export(scratch)
    data = scratch.read_bytes()
    if cached is not None:
        try:
            cached.parent.mkdir(parents=True, exist_ok=True)
            partial = cached.with_name(f".{cached.name}.{os.getpid()}.partial")
            partial.write_bytes(data)
            os.replace(partial, cached)  # whole or absent, even with several writers
        except OSError:
            pass
    return data
