"""perception.onnx_cache: an export happens once across processes for the same weights
bytes, never serves a model of other bytes, and a cache that is off or unwritable only
costs the export again."""

from __future__ import annotations

from pathlib import Path

from perception.onnx_cache import cache_dir, cache_key, exported_bytes


class _Export:
    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, path: Path) -> None:
        self.calls += 1
        path.write_bytes(b"onnx-%d" % self.calls)


def test_the_second_export_comes_from_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("PERCEPTION_CACHE", str(tmp_path / "cache"))
    weights = tmp_path / "w.pt"
    weights.write_bytes(b"weights")
    export = _Export()
    first = exported_bytes(weights, ("detector", None), export, tmp_path / "a.onnx")
    second = exported_bytes(weights, ("detector", None), export, tmp_path / "b.onnx")
    assert first == second == b"onnx-1" and export.calls == 1
    assert [p.name for p in (tmp_path / "cache").iterdir()] == [
        f"{cache_key(weights, ('detector', None))}.onnx"]
    # another input size, or other bytes under the same name: exported afresh
    assert exported_bytes(weights, ("detector", (416, 416)), export, tmp_path / "c.onnx") \
        == b"onnx-2"
    weights.write_bytes(b"weights, retrained")
    assert exported_bytes(weights, ("detector", None), export, tmp_path / "d.onnx") == b"onnx-3"


def test_off_and_unwritable_caches_export_every_time(tmp_path, monkeypatch):
    weights = tmp_path / "w.pt"
    weights.write_bytes(b"weights")
    export = _Export()
    monkeypatch.setenv("PERCEPTION_CACHE", "off")
    assert cache_dir() is None
    exported_bytes(weights, ("x",), export, tmp_path / "a.onnx")
    exported_bytes(weights, ("x",), export, tmp_path / "b.onnx")
    assert export.calls == 2
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("PERCEPTION_CACHE", str(blocker / "cache"))
    assert exported_bytes(weights, ("x",), export, tmp_path / "c.onnx") == b"onnx-3"
