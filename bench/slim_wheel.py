"""A pybullet wheel small enough to carry to a lent machine (64 MiB with the working tree).

The wheel holds ``pybullet_data`` (142 MB of robot models paddysim never loads), example
packages and extension modules with debug information (the official cp311 module: 134 MB,
9.4 MB without). This keeps the extension modules (``pybullet``, ``eglRenderer``) and the
``.dist-info``, strips debug sections only (``strip --strip-debug``: the symbol table
stays, which paddysim's shadow-pass switch reads, see paddysim/world/egl_shadow.py) and
writes a wheel of the same name with a fresh ``RECORD``.

Usage: ``python bench/slim_wheel.py IN.whl OUT_DIR``.
"""

from __future__ import annotations

import base64
import hashlib
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

KEEP_TOP = ("pybullet", "eglRenderer")


def _kept(name: str) -> bool:
    top = name.split("/", 1)[0]
    if top.endswith(".dist-info") or top.endswith(".libs"):
        return True
    return "/" not in name and top.split(".", 1)[0] in KEEP_TOP and name.endswith(".so")


def _record_line(name: str, data: bytes) -> str:
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    return f"{name},sha256={digest},{len(data)}"


def slim(wheel: str | Path, out_dir: str | Path) -> Path:
    """Write the slim copy of ``wheel`` into ``out_dir``; returns its path."""
    wheel, out_dir = Path(wheel), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / wheel.name
    strip = shutil.which("strip")
    with zipfile.ZipFile(wheel) as src, tempfile.TemporaryDirectory() as tmp:
        names = [n for n in src.namelist() if _kept(n) and not n.endswith("/RECORD")]
        record_name = next(n for n in src.namelist() if n.endswith(".dist-info/RECORD"))
        partial = target.with_suffix(".whl.tmp")
        lines = []
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED, compresslevel=9) as dst:
            for name in names:
                data = src.read(name)
                if name.endswith(".so") and strip:
                    path = Path(tmp) / Path(name).name
                    path.write_bytes(data)
                    subprocess.run([strip, "--strip-debug", str(path)], check=True)
                    data = path.read_bytes()
                dst.writestr(name, data)
                lines.append(_record_line(name, data))
            dst.writestr(record_name, "\n".join([*lines, f"{record_name},,"]) + "\n")
        partial.replace(target)
    return target


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__.strip().splitlines()[-1])
    print(slim(sys.argv[1], sys.argv[2]))
