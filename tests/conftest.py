"""Suite-wide order: the end-to-end tests marked ``slow`` run first.

``make test`` spreads the suite over both cores (pytest-xdist, ``-n 2``); a long test left
for last would keep one core busy while the other idles, so the slow ones start first and
the many short ones fill in around them. Within each group the collection order is kept.

Exported ONNX models (``runtime: auto`` exports the shipped weights) are cached in one
folder under the system's temporary folder for the whole suite and both workers, not in
the user's ``~/.cache`` (perception.onnx_cache names each model by the bytes it came from).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

os.environ.setdefault("PERCEPTION_CACHE",
                      str(Path(tempfile.gettempdir()) / f"perception-test-onnx-{os.getuid()}"))


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
