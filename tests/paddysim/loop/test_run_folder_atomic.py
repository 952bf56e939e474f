"""Run folders that never mix: a run is staged beside ``--out`` and moved into place only
when complete; a failed or interrupted run leaves an existing folder byte for byte as it was
and nothing of its own anywhere; a non-empty ``--out`` is refused unless ``--overwrite``,
which replaces the whole folder; the files line lists what the finished folder holds."""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import pytest

from paddysim.cli import main as paddysim_main
from perception.errors import InputError
from perception.fileio import staged_dir

FARMER = {"kind": "farmer", "height": 1.7, "start": [8.0, -1.0], "heading": 90}
TINY = {"seed": 3, "duration": 0.2, "camera": {"rate": 10, "width": 64, "height": 48},
        "transplanter": {"speed": 0.7, "start_pass": 2, "start_along": 10.0},
        "actors": [FARMER]}


def _plugin(tmp_path: Path, bad: str, name: str = "plug.py") -> Path:
    """A detector plug-in that gives one good box on frame 1, then ``bad`` (an expression,
    or a statement when it starts with ``raise``)."""
    then = bad if bad.startswith("raise") else f"return {bad}"
    path = tmp_path / name
    path.write_text("import numpy as np\nclass D:\n    frames = 0\n"
                    "    def detect(self, image):\n        self.frames += 1\n"
                    "        if self.frames == 1:\n"
                    "            return np.array([[4, 4, 20, 28, 0.9, 0]], np.float32)\n"
                    f"        {then}\n"
                    "def make(config):\n    return D()\n")
    return path


def _run(scenario: str, out: Path, *flags: str) -> int:
    return paddysim_main(["run", "scenario", scenario, "--frames", "2", "--quiet",
                          "--size", "64x48", "--tracker", "none", "--no-overlap",
                          "--out", str(out), *flags])


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _files_line(out: str) -> list[str]:
    m = re.search(r"^  files: (.*)$", out, re.M)
    assert m, out
    return m.group(1).split(", ")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    """A finished run folder (with its video) of crossing_farmer, made once."""
    out = tmp_path_factory.mktemp("recorded") / "run"
    assert _run("crossing_farmer", out, "--detector", "oracle") == 0
    assert (out / "video.mp4").is_file() and (out / "report.json").is_file()
    return out


@pytest.fixture
def earlier_run(tmp_path, recorded) -> Path:
    """A copy of ``recorded`` at tmp_path/runs/run, alone in its parent."""
    out = tmp_path / "runs" / "run"
    shutil.copytree(recorded, out)
    return out


def test_a_broken_plugin_into_an_existing_folder_changes_no_byte(tmp_path, capsys,
                                                                earlier_run):
    before = _snapshot(earlier_run)
    plugin = _plugin(tmp_path, "np.array([[30, 4, 20, 28, 0.9, 0]], np.float32)")
    code = _run("crossing_farmer", earlier_run, "--no-video", "--overwrite",
                "--detector", f"python:{plugin}:make")
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err, err
    assert f"detector plug-in {plugin}:make" in err and "on frame 2" in err, err
    assert "(column 3, x2)" in err, err
    assert _snapshot(earlier_run) == before
    assert sorted(p.name for p in earlier_run.parent.iterdir()) == ["run"]  # nothing hidden


def test_a_class_the_detector_lacks_is_refused_not_written(tmp_path, capsys):
    plugin = _plugin(tmp_path, "np.array([[4, 4, 20, 28, 0.9, 7]], np.float32)")
    out = tmp_path / "runs" / "new"
    code = _run("crossing_farmer", out, "--no-video", "--detector", f"python:{plugin}:make")
    err = capsys.readouterr().err
    assert code == 2 and "(column 6, class_id)" in err and "on frame 2" in err, err
    assert not (tmp_path / "runs").exists() or list((tmp_path / "runs").iterdir()) == []


def test_a_non_empty_out_is_refused_before_any_work(tmp_path, capsys):
    out = tmp_path / "taken"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    code = _run("crossing_farmer", out, "--no-video", "--detector", "oracle")
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert f"--out {out}" in err and "--overwrite" in err and len(err.splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]
    assert (out / "notes.txt").read_text() == "mine\n"
    (tmp_path / "file").write_text("x")
    assert _run("crossing_farmer", tmp_path / "file", "--detector", "oracle") == 2
    assert "exists and is not a folder" in capsys.readouterr().err


def test_an_empty_out_folder_is_used(tmp_path, capsys):
    out = tmp_path / "empty"
    out.mkdir()
    assert _run("crossing_farmer", out, "--no-video", "--detector", "oracle") == 0
    assert (out / "report.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty"]


def test_overwrite_replaces_the_whole_folder_and_the_files_line_is_what_is_there(
        tmp_path, capsys, earlier_run):
    (earlier_run / "notes.txt").write_text("left over\n")
    code = _run("crossing_farmer", earlier_run, "--no-video", "--overwrite",
                "--detector", "oracle")
    out = capsys.readouterr().out
    assert code == 0
    present = sorted(p.name for p in earlier_run.iterdir())
    assert "video.mp4" not in present and "notes.txt" not in present
    assert _files_line(out) == present
    assert sorted(p.name for p in earlier_run.parent.iterdir()) == ["run"]


def test_an_interrupted_run_leaves_nothing(tmp_path, capsys, earlier_run):
    before = _snapshot(earlier_run)
    plugin = _plugin(tmp_path, "raise KeyboardInterrupt")
    assert _run("crossing_farmer", earlier_run, "--overwrite",
                "--detector", f"python:{plugin}:make") == 130
    assert _snapshot(earlier_run) == before
    fresh = tmp_path / "runs" / "fresh"
    assert _run("crossing_farmer", fresh, "--detector", f"python:{plugin}:make") == 130
    assert sorted(p.name for p in earlier_run.parent.iterdir()) == ["run"]


def test_a_failed_other_scenario_keeps_the_folder_and_its_scenario_yaml(
        tmp_path, capsys, make_scenario, earlier_run):
    make_scenario(TINY, name="tiny_other")
    other = tmp_path / "tiny_other.yaml"
    before = _snapshot(earlier_run)
    plugin = _plugin(tmp_path, "np.array([[4, 4, 20, 28, np.nan, 0]])")
    code = _run(str(other), earlier_run, "--no-video", "--detector",
                f"python:{plugin}:make")
    assert code == 2 and "--overwrite" in capsys.readouterr().err  # refused outright
    code = _run(str(other), earlier_run, "--no-video", "--overwrite", "--detector",
                f"python:{plugin}:make")
    assert code == 2 and "(column 5, score)" in capsys.readouterr().err
    assert _snapshot(earlier_run) == before
    assert b"crossing_farmer" in before["report.json"]


def test_replay_refuses_a_taken_out_and_replaces_with_overwrite(tmp_path, capsys,
                                                                earlier_run):
    replay = tmp_path / "replayed"
    flags = ["--replay", str(earlier_run)]
    assert _replay(replay, *flags) == 0
    first = _snapshot(replay)
    assert _replay(replay, *flags) == 2 and "--overwrite" in capsys.readouterr().err
    assert _replay(replay, *flags, "--overwrite") == 0
    assert sorted(_snapshot(replay)) == sorted(first)
    assert _replay(earlier_run.parent, *flags, "--overwrite") == 2  # would hold the recording
    assert "is or holds the recorded run" in capsys.readouterr().err
    assert (earlier_run / "report.json").is_file()


def _replay(out: Path, *flags: str) -> int:
    return paddysim_main(["run", "scenario", "crossing_farmer", "--quiet", "--tracker", "sort",
                          "--out", str(out), *flags])


def test_a_suite_out_is_staged_and_refused_when_taken(tmp_path, capsys, make_scenario):
    make_scenario(TINY, name="tiny_suite")
    tiny = tmp_path / "tiny_suite.yaml"
    out = tmp_path / "suite"
    args = ["suite", "--scenarios", str(tiny), "--detector", "oracle", "--quiet",
            "--out", str(out)]
    assert paddysim_main(args) == 0
    first = sorted(p.name for p in out.iterdir())
    assert "summary.json" in first and "tiny_suite" in first
    assert paddysim_main(args) == 2 and "--overwrite" in capsys.readouterr().err
    (out / "notes.txt").write_text("x")
    assert paddysim_main([*args, "--overwrite", "--junit", str(out / "junit.xml")]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted([*first, "junit.xml"])
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["suite", "tiny_suite.yaml"])


# the staging helper itself (no simulator)

def _tree(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*")
            if p.is_file()}


def test_staged_dir_moves_in_only_on_success(tmp_path):
    target = tmp_path / "out"
    with staged_dir(target) as work:
        assert work.parent == tmp_path and work.name.startswith(".out.staging-")
        assert not target.exists()
        (work / "a.txt").write_text("a")
    assert _tree(target) == {"a.txt": b"a"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    mask = os.umask(0)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o777 & ~mask


@pytest.mark.parametrize("error", [RuntimeError("boom"), KeyboardInterrupt(), InputError("x")])
def test_staged_dir_leaves_the_old_folder_on_any_failure(tmp_path, error):
    target = tmp_path / "out"
    (target / "sub").mkdir(parents=True)
    (target / "sub" / "old.txt").write_text("old")
    with pytest.raises(type(error)), staged_dir(target, overwrite=True) as work:
        (work / "new.txt").write_text("new")
        raise error
    assert _tree(target) == {"sub/old.txt": b"old"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_staged_dir_overwrite_replaces_whole_and_refuses_without(tmp_path):
    target = tmp_path / "out"
    target.mkdir()
    (target / "old.txt").write_text("old")
    with pytest.raises(InputError, match=r"--out .*out: the folder exists and is not empty.*"
                                         r"--overwrite"), staged_dir(target):
        pytest.fail("the block must not run")
    with staged_dir(target, overwrite=True) as work:
        (work / "new.txt").write_text("new")
    assert _tree(target) == {"new.txt": b"new"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_staged_dir_refuses_the_current_folder(tmp_path, monkeypatch):
    (tmp_path / "here").mkdir()
    monkeypatch.chdir(tmp_path / "here")
    for where in (".", ".."):
        with pytest.raises(InputError, match="is the current folder or holds it"), \
                staged_dir(where, overwrite=True):
            pytest.fail("the block must not run")
