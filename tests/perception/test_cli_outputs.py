"""The command lines' output folders: ``perception track-video`` stages its folder and
refuses a non-empty ``--out`` unless ``--overwrite``; SIGTERM cleans up as Ctrl-C does."""

from __future__ import annotations

import argparse
import os
import signal
from pathlib import Path

from perception.cli import main as perception_main
from perception.clitools import run_cli
from perception.fileio import staged_dir

DETECTOR = ("import numpy as np\nclass D:\n    def detect(self, image):\n"
            "        return np.array([[4, 4, 20, 28, 0.9, 0]])\n"
            "def make(config):\n    return D()\n")


def _track_video(tmp_path: Path, video: Path, out: Path, *flags: str) -> int:
    plugin = tmp_path / "det.py"
    plugin.write_text(DETECTOR)
    return perception_main(["track-video", str(video), "--out", str(out), "--encoder",
                            "constant", "--threads", "1", "--detector",
                            f"python:{plugin}:make", *flags])


def test_track_video_refuses_a_non_empty_out_and_overwrite_replaces_it(tmp_path, video, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "old.txt").write_text("an earlier run's file")
    assert _track_video(tmp_path, video, out) == 2
    err = capsys.readouterr().err
    assert "--overwrite" in err and str(out) in err and "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["old.txt"]  # untouched

    assert _track_video(tmp_path, video, out, "--overwrite") == 0
    assert sorted(p.name for p in out.iterdir()) == ["det.txt", "report.json", "tracks.txt",
                                                     "video.mp4"]
    assert (out / "tracks.txt").read_text() == "3,1,4.00,4.00,16.00,24.00,1,-1,-1,-1\n"  # confirmed at n_init 3
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_sigterm_during_a_command_cleans_up_like_an_interrupt(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "kept.txt").write_text("before")

    def command(args: argparse.Namespace) -> int:
        with staged_dir(out, overwrite=True) as stage:
            (stage / "half.txt").write_text("half-written")
            os.kill(os.getpid(), signal.SIGTERM)
            raise AssertionError("SIGTERM did not interrupt the command")

    parser = argparse.ArgumentParser()
    parser.set_defaults(func=command)
    before = signal.getsignal(signal.SIGTERM)
    assert run_cli("test", parser, []) == 130
    assert signal.getsignal(signal.SIGTERM) == before  # the handler is put back
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no staging left
    assert (out / "kept.txt").read_text() == "before"
