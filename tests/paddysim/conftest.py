"""Shared fixtures for the simulator tests: small scenarios written on the fly."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from paddysim.scenario import load_scenario


@pytest.fixture
def make_scenario(tmp_path: Path):
    """Write a scenario dict to a file and load it (validated)."""

    def make(data: dict, name: str = "test_scenario"):
        path = tmp_path / f"{name}.yaml"
        path.write_text(yaml.safe_dump(data))
        return load_scenario(str(path))

    return make


@pytest.fixture(scope="module")
def warm(tmp_path_factory) -> None:
    """One refused run first, so that timed bad-input cases do not count the commands'
    imports."""
    from paddysim.cli import main

    path = tmp_path_factory.mktemp("warm") / "warm.yaml"
    path.write_text("duration: abc\n")
    main(["run", "scenario", str(path), "--out", str(path.parent / "out"), "--quiet"])
