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
