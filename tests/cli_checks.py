"""Checks the bad-input tests of both packages share (``tests/`` is on the import path:
its conftest lies there)."""

from __future__ import annotations


def refused(capsys, code: int, *words: str) -> str:
    """The command's stderr, asserting exit code 2, no traceback and every one of
    ``words`` in it."""
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err, err
    for word in words:
        assert word in err, (word, err)
    return err


def scenario_file_refused(main, capsys, tmp_path, name: str, text: str | bytes,
                          *words: str) -> str:
    """``paddysim run scenario FILE`` on ``text`` written to ``tmp_path/NAME.yaml``: refused
    (:func:`refused`, the file's name and ``words`` in the message) in under two seconds,
    with nothing written; the message."""
    import time

    path = tmp_path / f"{name}.yaml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    t0 = time.perf_counter()
    code = main(["run", "scenario", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    assert time.perf_counter() - t0 < 2.0  # bombs and deep nesting fail at once
    err = refused(capsys, code, path.name, *words)
    assert not (tmp_path / "out").exists()
    return err
