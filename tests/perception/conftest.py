"""Shared fixtures of the perception tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from perception import annotate


@pytest.fixture(scope="session")
def video(tmp_path_factory) -> Path:
    """A three-frame 32×32 H.264 video (frames grey 0, 40, 80), for ``perception
    track-video``."""
    path = tmp_path_factory.mktemp("video") / "three.mp4"
    writer = annotate.VideoWriter(path, 10.0)
    for k in range(3):
        writer.write(np.full((32, 32, 3), 40 * k, np.uint8))
    writer.close()
    return path
