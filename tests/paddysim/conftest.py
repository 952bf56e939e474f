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
