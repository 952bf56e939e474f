"""Atomic writing, the one implementation both packages use.

A file (:func:`atomic_path` and the ``write_*_atomic`` helpers) is written beside its target
under a hidden temporary name and renamed onto it when complete. A folder of files
(:func:`staged_dir`, a run folder) is written into a hidden staging folder beside it and
renamed into place when complete. Either way a crash, an interrupt or a bad input never
leaves a half-written file under a final name, nor anything of the failed attempt, and
never destroys what was there before.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from perception.errors import InputError

__all__ = ["atomic_path", "check_out_dir", "staged_dir", "write_bytes_atomic",
           "write_json_atomic", "write_text_atomic"]


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to (by any library); renamed onto ``path``
    when the block succeeds, removed when it raises (also on an interrupt). The file gets
    the usual permissions (0o666 less the umask)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".tmp{path.suffix}",
                               dir=path.parent)
    os.close(fd)
    try:
        os.chmod(tmp, 0o666 & ~_umask())
        yield Path(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """``data`` into ``path`` atomically; returns ``path``."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """``text`` (UTF-8) into ``path`` atomically; returns ``path``."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_json_atomic(path: str | os.PathLike, data: Any) -> Path:
    """``data`` as indented JSON (and a newline) into ``path`` atomically."""
    return write_text_atomic(path, json.dumps(data, indent=2) + "\n")


def file_sha256(path: str | os.PathLike) -> str:
    """Hex SHA-256 of a file's bytes, read in 1 MiB blocks."""
    import hashlib

    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _is_empty_dir(path: Path) -> bool:
    with os.scandir(path) as entries:
        return next(entries, None) is None


def check_out_dir(path: str | os.PathLike, overwrite: bool = False,
                  flag: str = "--out") -> Path:
    """``path`` as an output folder a run may (re)place: absent, an empty folder, or, with
    ``overwrite``, a folder whose whole content the run replaces. Anything else (a file,
    a non-empty folder without ``overwrite``, the current folder or one above it) is an
    :class:`InputError` naming ``flag`` and the folder."""
    path = Path(path)
    if not path.exists() and not path.is_symlink():
        return path
    if not path.is_dir():
        raise InputError(f"{flag} {path}: exists and is not a folder; give a folder that "
                         "does not exist yet, or an empty one.")
    here = Path.cwd().resolve()
    if path.resolve() == here or path.resolve() in here.parents:
        raise InputError(f"{flag} {path}: is the current folder or holds it; a run replaces "
                         "its output folder whole, so give a folder of its own.")
    if overwrite or _is_empty_dir(path):
        return path
    raise InputError(f"{flag} {path}: the folder exists and is not empty, and a run never "
                     "mixes its files with another's; give a new folder, or add --overwrite "
                     "to replace that folder and everything in it.")


@contextlib.contextmanager
def staged_dir(path: str | os.PathLike, overwrite: bool = False,
               flag: str = "--out") -> Iterator[Path]:
    """A hidden staging folder beside ``path`` (same parent) to write a folder of files
    into. When the block succeeds it is renamed onto ``path``: an absent or empty ``path``
    simply, a non-empty one (only with ``overwrite``) replaced whole, its old files gone.
    When the block raises (an error or an interrupt) the staging folder is removed and
    ``path`` is left exactly as it was. ``path`` is checked first by :func:`check_out_dir`
    (``flag`` names it in the message)."""
    path = check_out_dir(path, overwrite, flag)
    parent = path.parent
    parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{path.name}.staging-", dir=parent))
    try:
        os.chmod(stage, 0o777 & ~_umask())
        yield stage
        _move_into_place(stage, path, overwrite, flag)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise


def _move_into_place(stage: Path, path: Path, overwrite: bool, flag: str) -> None:
    """Rename ``stage`` onto ``path``; an existing non-empty ``path`` is moved aside first
    (and removed once the new folder is in place)."""
    if not path.exists() and not path.is_symlink():
        os.rename(stage, path)
        return
    check_out_dir(path, overwrite, flag)  # it may have changed while the run ran
    if path.is_dir() and not path.is_symlink() and _is_empty_dir(path):
        os.rename(stage, path)  # onto an empty folder: one rename
        return
    old = Path(tempfile.mkdtemp(prefix=f".{path.name}.replaced-", dir=path.parent))
    try:
        os.rename(path, old / path.name)
    except BaseException:
        os.rmdir(old)
        raise
    try:
        os.rename(stage, path)
    except BaseException:
        os.rename(old / path.name, path)  # the old folder back, as it was
        os.rmdir(old)
        raise
    shutil.rmtree(old, ignore_errors=True)
