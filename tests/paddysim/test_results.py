"""``paddysim results``: the committed docs/results pages are their generation, and a bad
page exits 2 naming the file and the field."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from paddysim import cli
from paddysim.commands import results
from paddysim.commands.results import generate
from perception.clitools import run_cli
from perception.tables import markdown_table

ROOT = Path(__file__).resolve().parents[2]


def main(argv: list[str]) -> int:
    """``paddysim results …`` through the CLI's own dispatch (exit codes, messages)."""
    parser = argparse.ArgumentParser(prog="paddysim")
    results.register(parser.add_subparsers(dest="command", required=True))
    return run_cli("paddysim", parser, argv)


def test_the_command_is_registered() -> None:
    assert "paddysim.commands.results" in cli._COMMAND_MODULES


def test_committed_pages_equal_a_fresh_generation() -> None:
    pages = generate(ROOT / "docs" / "results" / "data")
    assert {"README.md", "measured.md", "trackers.md", "avoidance.md"} <= set(pages)
    for name, text in pages.items():
        assert (ROOT / "docs" / "results" / name).read_text(encoding="utf-8") == text, name
    assert main(["results", "--data", str(ROOT / "docs/results/data"), "--out",
                 str(ROOT / "docs/results"), "--check"]) == 0


def test_writes_pages_and_check_sees_a_stale_one(tmp_path, capsys) -> None:
    data, out = tmp_path / "data", tmp_path / "out"
    data.mkdir()
    (data / "a.json").write_text(json.dumps({"title": "A", "sections": [
        {"heading": "h", "table": {"headers": ["x", "y"], "rows": [["1", None]]}}]}))
    assert main(["results", "--data", str(data), "--out", str(out)]) == 0
    assert "| 1 | – |" in (out / "a.md").read_text() and "[A](a.md)" in (out / "README.md").read_text()
    (out / "a.md").write_text("edited\n")
    assert main(["results", "--data", str(data), "--out", str(out), "--check"]) == 1
    assert "a.md: differs" in capsys.readouterr().out


BAD_PAGES = [
    b"\xff\xfe not utf-8",
    b"{not json",
    b"[]",
    json.dumps({"title": 3}).encode(),
    json.dumps({"title": "t", "intro": "one string"}).encode(),
    json.dumps({"title": "t", "sections": {}}).encode(),
    json.dumps({"title": "t", "sections": [{"text": []}]}).encode(),
    json.dumps({"title": "t", "sections": [{"heading": "h", "table": {"headers": ["a"],
                                                                      "rows": [["1", "2"]]}}]}).encode(),
    json.dumps({"title": "t", "sections": [{"heading": "h", "pem_validate": "../x.json"}]}).encode(),
    json.dumps({"title": "t", "sections": [{"heading": "h", "pem_validate": "missing.json"}]}).encode(),
    json.dumps({"title": "t", "sections": [{"heading": "h", "pem_validate": "v.json"}]}).encode(),
]


@pytest.mark.parametrize("content", BAD_PAGES)
def test_a_bad_page_exits_2_naming_the_file(tmp_path, capsys, content: bytes) -> None:
    data = tmp_path / "data"
    data.mkdir()
    (data / "page.json").write_bytes(content)
    (data / "v.json").write_text(json.dumps({"modes": ["pem"], "rows": [
        {"policy": "p", "scenario": "s", "pem": {"collision_rate": "x", "finish_rate": 1,
                                                  "mean_time_to_finish_s": 1}}]}))
    assert main(["results", "--data", str(data), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert ".json" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_markdown_table_escapes_pipes_and_checks_widths() -> None:
    assert markdown_table(["a", "b"], [["x|y", 1]]) == "| a | b |\n|---|---|\n| x\\|y | 1 |"
    with pytest.raises(ValueError):
        markdown_table(["a"], [[1, 2]])
