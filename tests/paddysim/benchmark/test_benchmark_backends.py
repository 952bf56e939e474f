"""The benchmark's backends give the same episode rows (wall time aside)."""

from __future__ import annotations

import pytest

from paddysim.envs.config import merge
from paddysim.hazard.benchmark_backends import ProcessBackend, SerialBackend, make_backend
from paddysim.hazard.benchmark_cases import BENCHMARK_DIR
from paddysim.hazard.benchmark_episode import EpisodeSpec
from paddysim.sweep.backends import ray_available
from perception.errors import InputError


def _specs(seeds=(0,)):
    config = merge({"time_limit": 60.0, "randomize": {"max_delay": 0.0}})
    return [EpisodeSpec("walking_along_lane", str(BENCHMARK_DIR / "v1" /
                                                  "walking_along_lane.yaml"),
                        "hazard", s, "ground_truth", "stop_until_clear", config)
            for s in seeds]


def _same(a: dict, b: dict) -> None:
    assert {k: v for k, v in a.items() if k != "wall_s"} == \
        {k: v for k, v in b.items() if k != "wall_s"}


@pytest.mark.slow
def test_process_backend_rows_equal_serial_ones():
    specs = _specs((0, 1, 2))
    serial = {r["key"]: r for r in SerialBackend().run(specs)}
    backend = ProcessBackend(1)
    backend.episodes_per_process = 2  # seeds 0 and 1 share a process, seed 2 gets a new one
    pooled = {r["key"]: r for r in backend.run(specs)}
    assert set(serial) == set(pooled) == {f"walking_along_lane/seed{s}" for s in (0, 1, 2)}
    for key, row in serial.items():
        assert row["status"] == "ok", row
        _same(row, pooled[key])


def test_a_dead_worker_process_costs_its_episode_only(tmp_path, monkeypatch):
    (tmp_path / "dying_worker.py").write_text(
        "import sys\nline = sys.stdin.readline()\n"
        "sys.stderr.write('the renderer crashed on ' + line[:9])\nsys.exit(3)\n")
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    backend = ProcessBackend(1)
    backend.worker_module = "dying_worker"
    rows = list(backend.run(_specs((0, 1))))
    assert [r["key"] for r in rows] == ["walking_along_lane/seed0", "walking_along_lane/seed1"]
    for row in rows:  # each episode got a fresh process after the one before died
        assert row["status"] == "failed"
        assert "exit code 3" in row["error"] and "the renderer crashed on" in row["error"]


def test_a_failing_episode_is_a_failed_row():
    spec = EpisodeSpec("x", "/no/such/case.yaml", "hazard", 0, "ground_truth",
                       "stop_until_clear", merge(None))
    (row,) = SerialBackend().run([spec])
    assert row["status"] == "failed" and "no such scenario file" in row["error"]
    assert row["key"] == "x/seed0"


def test_unknown_backend_or_stray_address_is_bad_input():
    with pytest.raises(InputError, match="serial, process, ray"):
        make_backend("cluster")
    with pytest.raises(InputError, match="--backend ray"):
        make_backend("process", address="auto")


@pytest.mark.ray
@pytest.mark.slow
@pytest.mark.skipif(not ray_available(), reason="ray is not installed")
def test_ray_backend_rows_equal_serial_ones():
    specs = _specs()
    (serial,) = SerialBackend().run(specs)
    (remote,) = make_backend("ray", workers=1).run(specs)
    _same(serial, remote)


def test_longest_expected_drives_are_handed_out_first():
    from paddysim.hazard.benchmark import expected_drive_s, longest_first

    config = merge({"goal_distance": 20.0})
    cases = ("crossing_near_fast", "head_on", "crossing_near_slow")
    specs = [EpisodeSpec(c, str(BENCHMARK_DIR / "v1" / f"{c}.yaml"), "hazard", s,
                         "ground_truth", "stop_until_clear", config)
             for c in cases for s in (0, 1)]
    drives = {s.case: expected_drive_s(s) for s in specs}
    # 20 m at the scenarios' 0.4, 0.7 and 1.0 m/s
    assert drives == pytest.approx({"crossing_near_slow": 50.0, "head_on": 28.571,
                                    "crossing_near_fast": 20.0}, abs=1e-3)
    assert [s.key for s in longest_first(specs)] == [
        "crossing_near_slow/seed0", "crossing_near_slow/seed1", "head_on/seed0",
        "head_on/seed1", "crossing_near_fast/seed0", "crossing_near_fast/seed1"]
