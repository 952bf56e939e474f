"""Mesh folders of processes that ended without their exit handlers are removed by the
next process that makes one; a live process's folder, and anything else, stays."""

from __future__ import annotations

import os
import subprocess
import sys

from paddysim.world.meshes import PREFIX, remove_orphans


def test_only_folders_of_ended_processes_are_removed(tmp_path):
    ended = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                           capture_output=True, text=True, check=True)
    dead = int(ended.stdout)
    orphan = tmp_path / f"{PREFIX}{dead}-abc"
    (orphan / "x.obj").parent.mkdir()
    (orphan / "x.obj").write_text("v 0 0 0\n")
    mine = tmp_path / f"{PREFIX}{os.getpid()}-def"
    mine.mkdir()
    unnamed = tmp_path / f"{PREFIX}k_h781h0"  # the old naming: no process id, left alone
    unnamed.mkdir()
    other = tmp_path / "unrelated-123-x"
    other.mkdir()
    assert remove_orphans(tmp_path) == [orphan.name]
    assert not orphan.exists() and mine.is_dir() and unnamed.is_dir() and other.is_dir()


def test_a_rendering_process_names_its_folder_by_its_pid(tmp_path):
    code = ("import os, tempfile, numpy as np\n"
            "from paddysim.world.meshes import ObjCache, boxes\n"
            "p = ObjCache.path(boxes(np.zeros((1, 3)), np.ones((1, 3))))\n"
            "print(os.getpid(), p)\n"
            "os._exit(0)  # no exit handlers: the folder stays, as a pool worker's does\n")
    env = {**os.environ, "TMPDIR": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env=env).stdout.split()
    folder = tmp_path / f"{PREFIX}{out[0]}-"
    left = [p for p in tmp_path.iterdir() if p.name.startswith(folder.name)]
    assert len(left) == 1 and out[1].startswith(str(left[0]))
    assert remove_orphans(tmp_path) == [left[0].name]
