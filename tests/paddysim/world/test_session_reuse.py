"""A world built on a kept EGL session renders the bytes of one on a fresh session."""

from __future__ import annotations

import hashlib

import pytest

from paddysim.world import bullet
from paddysim.world.world import World

SCENE = {"transplanter": {"speed": 0.7, "start_pass": 6, "start_along": 10.0},
         "actors": [{"kind": "farmer", "start": [6.0, 0.5], "heading": 90, "height": 1.7},
                    {"kind": "buffalo", "start": [12.0, -2.0], "heading": 30}]}
OTHER = {"actors": [{"kind": "farmer", "start": [4.0, -1.0], "heading": 0, "height": 1.5}]}


@pytest.fixture(autouse=True)
def _no_session_left():
    """Each test ends with no kept session, so later tests get fresh ones."""
    yield
    bullet.release_idle()


def _frames(scenario, n: int = 6) -> tuple[list[str], int]:
    with World(scenario) as world:
        if not world.session.egl:
            pytest.skip("the EGL renderer plugin did not load")
        hashes = []
        for _ in range(n):
            world.step(0.7)
            f = world.render()
            hashes.append(hashlib.sha1(f.rgb.tobytes() + f.seg.tobytes() +
                                       f.depth_m.tobytes()).hexdigest())
        return hashes, world.session.client


def test_a_kept_session_renders_what_a_fresh_one_does(make_scenario, monkeypatch):
    scene, other = make_scenario(SCENE), make_scenario(OTHER)
    monkeypatch.delenv(bullet.REUSE_ENV, raising=False)
    bullet.release_idle()
    fresh, _ = _frames(scene)
    assert not bullet._IDLE  # off by default: disconnected
    monkeypatch.setenv(bullet.REUSE_ENV, "1")
    _, client = _frames(other)  # a different scene first, whose session is kept
    assert [s.client for s in bullet._IDLE] == [client]
    again, reused_client = _frames(scene)
    assert reused_client == client
    assert again == fresh


def test_closing_twice_keeps_one_session_once(monkeypatch):
    monkeypatch.setenv(bullet.REUSE_ENV, "1")
    bullet.release_idle()
    session = bullet.connect(0.1)
    if not session.egl:
        pytest.skip("the EGL renderer plugin did not load")
    session.close()
    session.close()
    assert len(bullet._IDLE) == 1
    taken = bullet.connect(0.1)
    assert taken.client == session.client and not bullet._IDLE
    taken.close()
    bullet.release_idle()
    assert not bullet._IDLE
