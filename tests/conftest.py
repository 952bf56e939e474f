"""Suite-wide order: the end-to-end tests marked ``slow`` run first.

``make test`` spreads the suite over both cores (pytest-xdist, ``-n 2``); a long test left
for last would keep one core busy while the other idles, so the slow ones start first and
the many short ones fill in around them. Within each group the collection order is kept.
"""

from __future__ import annotations

import pytest


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
