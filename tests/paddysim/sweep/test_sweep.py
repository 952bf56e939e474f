"""paddysim sweep: grid parsing, the local backend on a small grid (rows, settings applied,
resume, a failing setting recorded), bad input, and the Ray backend when Ray is here."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import pytest

from paddysim import cli
from paddysim.sweep import LocalBackend, make_plan, parse_seeds, parse_settings, run_sweep
from paddysim.sweep.backends import ray_available
from paddysim.sweep.grid import RunOptionsSpec, expand, run_key
from paddysim.sweep.results import ResultsTable, read_rows
from paddysim.sweep.summary import mean_ci
from perception.errors import InputError

FRAMES = "6"
BASE = ["sweep", "--scenarios", "crossing_farmer", "--seeds", "0", "--frames", FRAMES,
        "--set", "detector.kind=oracle", "--workers", "2", "--quiet"]


def rows_of(out: Path) -> list[dict]:
    with open(out / "results.csv", newline="") as fh:
        return list(csv.DictReader(fh))


# --- grid parsing -------------------------------------------------------------------------

def test_parse_seeds_ranges_and_lists():
    assert parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert parse_seeds("0,3,5") == [0, 3, 5]
    assert parse_seeds("7, 2-3 ,2") == [2, 3, 7]
    assert parse_seeds("0-99") == list(range(100))


@pytest.mark.parametrize("bad", ["", "a", "5-2", "-1", "1-", "1.5", "0,,2"])
def test_parse_seeds_rejects(bad):
    with pytest.raises(InputError):
        parse_seeds(bad)


def test_parse_settings_values_are_yaml_scalars():
    grid = parse_settings(["tracker.max_age=15,30", "detector.kind=oracle",
                           "oracle.miss_rate=0,0.5,0"])
    assert grid == {"tracker.max_age": [15, 30], "detector.kind": ["oracle"],
                    "oracle.miss_rate": [0, 0.5]}
    for bad in (["tracker.max_age"], ["=1"], ["a=1,"], ["a=1", "a=2"]):
        with pytest.raises(InputError):
            parse_settings(bad)


def test_expand_is_the_cartesian_product_with_stable_keys():
    grid = parse_settings(["tracker.max_age=15,30", "oracle.miss_rate=0,0.1,0.2"])
    opts = RunOptionsSpec(frames=5)
    specs = expand(["a", "b"], {"a": [0, 1], "b": [4]}, grid, opts)
    assert len(specs) == (2 + 1) * 2 * 3
    assert len({s.key for s in specs}) == len(specs)
    assert specs[0].settings == {"tracker.max_age": 15, "oracle.miss_rate": 0}
    # the key depends on the values, not on the order of the --set flags
    same = run_key("a", 0, {"oracle.miss_rate": 0, "tracker.max_age": 15}, opts)
    assert same == specs[0].key and same.startswith("a-s0-")
    assert run_key("a", 0, specs[0].settings, RunOptionsSpec(frames=6)) != same
    assert expand(["a"], {"a": [3]}, {}, opts)[0].settings == {}


def test_mean_ci():
    mean, half = mean_ci([1.0, 2.0, 3.0])
    assert mean == 2.0 and half == pytest.approx(2.4841, abs=1e-3)  # t(0.975, 2) * 1/sqrt(3)
    assert mean_ci([5.0]) == (5.0, None)


def test_results_table_ignores_a_cut_line_and_keeps_the_latest_row(tmp_path):
    table = ResultsTable(tmp_path, ["tracker.max_age"])
    table.add({"run_key": "k1", "scenario": "s", "seed": 0, "tracker.max_age": 5,
               "status": "failed", "error": "boom, again"})
    table.add({"run_key": "k2", "scenario": "s", "seed": 1, "tracker.max_age": 5,
               "MOTA": 0.5, "status": "ok"})
    table.add({"run_key": "k1", "scenario": "s", "seed": 0, "tracker.max_age": 5,
               "MOTA": 0.7, "status": "ok"})
    with open(tmp_path / "results.csv", "a") as fh:
        fh.write("k3,s,2,5,0.1")  # a line cut short by a kill
    header, rows = read_rows(tmp_path / "results.csv")
    assert list(rows) == ["k2", "k1"] and rows["k1"]["MOTA"] == "0.7"
    assert ResultsTable(tmp_path, []).finished_ok() == {"k1", "k2"}
    table.add({"run_key": "k4", "scenario": "s", "seed": 3, "oracle.score": 0.9,
               "status": "ok"})  # a new setting column: the file is rewritten
    header, rows = read_rows(tmp_path / "results.csv")
    assert "oracle.score" in header and set(rows) == {"k1", "k2", "k4"}


# --- bad input: exit 2, nothing runs -------------------------------------------------------

@pytest.mark.parametrize("args", [
    ["--scenarios", "no_such_scenario"],
    ["--scenarios", "crossing_farmer", "--seeds", "9-3"],
    ["--scenarios", "crossing_farmer", "--set", "tracker.no_such_key=1,2"],
    ["--scenarios", "crossing_farmer", "--set", "tracker=1"],
    ["--scenarios", "crossing_farmer", "--address", "auto"],
    ["--scenarios", "crossing_farmer", "--set", "detector.weights=/no/such/weights.pt"],
])
def test_bad_input_exits_2_before_anything_runs(tmp_path, capsys, args):
    out = tmp_path / "sweep"
    assert cli.main(["sweep", *args, "--out", str(out)]) == 2
    assert "error" in capsys.readouterr().err
    assert not out.exists()


def test_ray_backend_without_ray_is_bad_input(tmp_path, monkeypatch, capsys):
    # Ray hidden from the import system: the backend is refused before anything runs
    monkeypatch.setitem(sys.modules, "ray", None)
    assert cli.main([*BASE, "--backend", "ray", "--out", str(tmp_path / "s")]) == 2
    assert "Ray is not installed" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


# --- the local backend ---------------------------------------------------------------------

def test_local_grid_rows_settings_failures_and_resume(tmp_path, capsys):
    out = tmp_path / "sweep"
    grid = [*BASE, "--set", "oracle.miss_rate=0,1", "--out", str(out)]
    # a value the schema allows but the run cannot use (a plug-in that does not import)
    # fails its runs: recorded, not fatal (a value the schema refuses exits 2 before any)
    bad = "python:no_such_plugin_module_x:make"
    assert cli.main([*grid[:-2], "--set", f"tracker.kind=deepsort,{bad}",
                     "--out", str(out)]) == 1
    rows = rows_of(out)
    assert len(rows) == 4
    by = {(r["oracle.miss_rate"], r["tracker.kind"]): r for r in rows}
    assert {r["status"] for k, r in by.items() if k[1] == "deepsort"} == {"ok"}
    failed = [r for k, r in by.items() if k[1] == bad]
    assert [r["status"] for r in failed] == ["failed", "failed"]
    assert all(r["error"] for r in failed)
    # the settings reached the runs: no misses → full recall; all missed → none
    assert float(by[("0", "deepsort")]["recall"]) == 1.0
    assert float(by[("1", "deepsort")]["recall"]) == 0.0
    assert int(by[("1", "deepsort")]["FN"]) > int(by[("0", "deepsort")]["FN"])
    for r in rows:
        assert r["scenario"] == "crossing_farmer" and r["seed"] == "0"
        assert r["detector.kind"] == "oracle"
        files = sorted(p.name for p in (out / "runs" / r["run_key"]).iterdir())
        assert files == (["report.json"] if r["status"] == "ok" else ["error.txt"])
    summary = (out / "summary.md").read_text()
    assert "oracle.miss_rate" in summary and "Failed runs" in summary
    assert (out / "plots" / "MOTA.png").is_file()

    # resume: the finished runs are skipped (nothing runs again), the failed rows stay
    report = out / "runs" / by[("0", "deepsort")]["run_key"] / "report.json"
    stamp = report.stat().st_mtime_ns
    capsys.readouterr()
    assert cli.main([*grid[:-2], "--set", "tracker.kind=deepsort", "--out", str(out)]) == 0
    assert "0 ran ok, 0 failed, 2 already done" in capsys.readouterr().out
    assert report.stat().st_mtime_ns == stamp
    assert len(rows_of(out)) == 4


def test_a_run_past_its_timeout_is_killed_and_recorded(tmp_path):
    plan = make_plan(["crossing_farmer"], tmp_path, seeds="0",
                     settings=["detector.kind=oracle"], frames=5)
    row = LocalBackend(1, timeout=0.2).run_spec(plan.specs[0])
    assert row["status"] == "failed" and "timed out" in row["error"]
    assert row["run_key"] == plan.specs[0].key


# --- the Ray backend -----------------------------------------------------------------------

@pytest.mark.ray
@pytest.mark.skipif(not ray_available(), reason="ray is not installed")
def test_ray_backend_on_a_local_two_cpu_instance(tmp_path):
    from paddysim.sweep import RayBackend

    plan = make_plan(["crossing_farmer"], tmp_path, seeds="0",
                     settings=["detector.kind=oracle", "oracle.miss_rate=0,1",
                               "tracker.kind=deepsort,python:no_such_plugin_module_x:make"],
                     frames=int(FRAMES))
    outcome = run_sweep(plan, RayBackend(workers=2), progress=False)
    assert (outcome.ok, outcome.failed, outcome.exit_code) == (2, 2, 1)
    by = {(r["oracle.miss_rate"], r["tracker.kind"]): r for r in rows_of(tmp_path)}
    rows = {m: r for (m, kind), r in by.items() if kind == "deepsort"}
    assert float(rows["0"]["recall"]) == 1.0 and float(rows["1"]["recall"]) == 0.0
    bad = [r for (m, kind), r in by.items() if kind != "deepsort"]
    assert all(r["status"] == "failed" and "InputError" in r["error"] for r in bad)
    # same runs, same figures as the local backend (timings aside)
    local = LocalBackend(1).run_spec(plan.specs[0])
    for fig in ("mIoU", "MOTA", "IDF1", "HOTA", "FN"):
        assert float(rows["0"][fig]) == pytest.approx(float(local[fig]))


def test_parquet_beside_the_csv_when_pyarrow_is_here(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    table = ResultsTable(tmp_path, ["tracker.max_age"])
    table.add({"run_key": "k1", "scenario": "s", "seed": 0, "tracker.max_age": 5,
               "MOTA": 0.5, "IDSW": 2, "status": "ok"})
    table.add({"run_key": "k2", "scenario": "s", "seed": 1, "tracker.max_age": 9,
               "status": "failed", "error": "boom"})
    data = pq.read_table(table.close()).to_pydict()
    assert data["seed"] == [0, 1] and data["MOTA"] == [0.5, None]
    assert data["error"] == ["", "boom"] and data["tracker.max_age"] == [5, 9]
