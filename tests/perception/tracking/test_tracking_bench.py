"""The tracker benchmark's JSON layout (tiny run)."""

from __future__ import annotations

import numpy as np

from perception.tracking import bench


def test_bench_json_keys(monkeypatch) -> None:
    monkeypatch.setattr(bench, "SIZES", (5,))
    monkeypatch.setattr(bench, "_peer_status", lambda: (False, "not installed"))
    r = bench.run(repeats=5, warmup=3)
    assert set(r["ms_per_update"]) == {"5"} and r["ms_per_update"]["5"] > 0
    assert r["peer_ms_per_update"] is None and r["speedup"] is None
    assert r["peer"]["status"] == "skipped" and "not installed" in r["peer"]["note"]


def test_bench_frames_are_deterministic() -> None:
    a, b = bench.make_frames(5, 3), bench.make_frames(5, 3)
    for fa, fb in zip(a, b, strict=True):
        for x, y in zip(fa, fb, strict=True):
            np.testing.assert_array_equal(x, y)
