"""The shipped perception error model and ``paddysim pem validate`` (pem vs tracks)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from paddysim.cli import main as cli_main
from paddysim.envs.paddy_avoid import PaddyAvoidEnv
from paddysim.pem import validate
from paddysim.pem.model import PerceptionErrorModel


def test_the_shipped_model_loads_and_the_env_samples_from_it():
    model = PerceptionErrorModel.load()  # the default: version 2, fitted on the shipped stack
    src = model.data["fitted_from"]
    assert model.version == 2 and len(src["runs"]) == 26 and src["frames"] >= 3000
    assert sum("/near-" in run for run in src["runs"]) == 10  # the near-range scenes
    v1 = PerceptionErrorModel.load("assets/pem/pem.json")  # the previous default still loads
    assert v1.version == 1
    # the model answers everywhere, and the near field is worse than mid range
    assert 0.0 <= model.p_detect("person", "walk", 0.5, 0.3) <= 1.0
    assert model.p_detect("person", "walk", 8.0, 1.0) > 0.8
    env = PaddyAvoidEnv(scenario="head_on_approach", obs="pem")
    obs, _ = env.reset(seed=1)
    seen = 0
    for _ in range(60):
        obs, *_ = env.step(np.array([0.0, 0.0], np.float32))
        seen += int(obs["obstacles"][0, 0] > 0.5)
    env.close()
    assert seen > 30  # the farmer walking up is tracked most of the time


def test_validate_cli_writes_the_table_json(tmp_path, capsys):
    out = tmp_path / "v.json"
    rc = cli_main(["pem", "validate", "--policies", "always_go,stop_if_in_path",
                   "--scenarios", "head_on_approach", "--episodes", "2",
                   "--modes", "ground_truth,pem", "--json", str(out), "--quiet"])
    assert rc == 0
    report = json.loads(out.read_text())
    assert report["episodes"] == 2 and report["modes"] == ["ground_truth", "pem"]
    rows = {r["policy"]: r for r in report["rows"]}
    assert set(rows) == {"always_go", "stop_if_in_path"}
    for r in rows.values():
        assert len(r["pem"]["per_episode"]) == 2
        assert r["collision_gap"] is None and r["agree"] is None  # no tracks mode asked
    # always_go ignores its observation: the same seeds give the same episodes in every mode
    assert rows["always_go"]["pem"]["per_episode"] == \
        rows["always_go"]["ground_truth"]["per_episode"]
    # the memoryless rule loses the farmer in the blind zone under pem, not on ground truth
    assert rows["stop_if_in_path"]["ground_truth"]["collision_rate"] == 0.0
    assert rows["stop_if_in_path"]["pem"]["collision_rate"] == 1.0
    assert "| stop_if_in_path | head_on_approach |" in capsys.readouterr().out


def test_cell_gap_and_agreement():
    report = {"modes": ["pem", "tracks"], "rows": []}
    for pem, tracks in ((0.3, 0.25), (0.5, 0.1)):
        row = {"policy": "p", "scenario": "s", "collision_gap": round(pem - tracks, 4),
               "agree": abs(pem - tracks) <= 0.1}
        for mode, rate in (("pem", pem), ("tracks", tracks)):
            row[mode] = {"collision_rate": rate, "finish_rate": 1 - rate,
                         "mean_time_to_finish_s": 40.0}
        report["rows"].append(row)
    validate.tally(report)
    assert (report["agreeing"], report["compared"]) == (1, 2)
    assert "**no**" in validate.markdown(report)


@pytest.mark.parametrize("args", [
    ["--policies", "nope"], ["--modes", "pem,radar"], ["--scenarios", "no_such_scene"],
    ["--model", "/nonexistent/pem.json"], ["--tolerance", "2"], ["--episodes", "0"]])
def test_validate_bad_input_exits_2(args, capsys):
    assert cli_main(["pem", "validate", *args, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.strip()


def test_spearman_by_hand():
    assert validate.spearman([1.0, 2.0, 3.0], [10.0, 20.0, 30.0]) == 1.0
    assert validate.spearman([1.0, 2.0, 3.0], [3.0, 2.0, 1.0]) == -1.0
    # ties take average ranks: (1.5, 1.5, 3) against (1, 2.5, 2.5) correlate at 0.5
    assert validate.spearman([0.0, 0.0, 1.0], [0.0, 1.0, 1.0]) == 0.5
    assert validate.spearman([0.0, 0.0, 0.0], [0.0, 1.0, 1.0]) is None  # a constant side
    assert validate.spearman([0.0, 1.0], [0.0, 1.0]) is None  # too few policies


def _cell(collisions: list[bool], times: list[float]) -> dict:
    return {"per_episode": [{"collision": c, "reached_goal": not c, "time_s": t}
                            for c, t in zip(collisions, times, strict=True)]}


def test_policy_level_agreement_pools_scenarios():
    rows = [
        {"policy": "a", "scenario": "s1", "pem": _cell([True, False], [0, 40]),
         "tracks": _cell([True, True], [0, 0])},
        {"policy": "a", "scenario": "s2", "pem": _cell([False, False], [30, 50]),
         "tracks": _cell([False, False], [35, 45])},
        {"policy": "b", "scenario": "s1", "pem": _cell([False, False], [60, 60]),
         "tracks": _cell([False, False], [70, 70])},
        {"policy": "c", "scenario": "s1", "pem": _cell([True, True], [0, 0]),
         "tracks": _cell([True, False], [0, 20])},
        # a scenario with pem only (its tracks job not run yet): left out of the pooling
        {"policy": "c", "scenario": "s2", "pem": _cell([False, False], [50, 50])},
    ]
    level = validate.rank_agreement(rows, ["a", "b", "c", "d"], tolerance=0.1)
    a = level["per_policy"]["a"]
    assert a["scenarios"] == 2 and a["pem"]["episodes"] == 4
    assert a["pem"]["collision_rate"] == 0.25 and a["tracks"]["collision_rate"] == 0.5
    assert a["pem"]["mean_time_to_finish_s"] == 40.0  # (40 + 30 + 50) / 3
    assert a["collision_gap"] == -0.25 and not a["within_tolerance"]
    assert level["per_policy"]["d"] == {"scenarios": 0}  # not run: not compared
    assert level["compared_policies"] == 3 and level["within_tolerance"] == 1
    # collision pem (0.25, 0, 1) against tracks (0.5, 0, 0.5): ranks (2, 1, 3) / (2.5, 1, 2.5)
    assert level["spearman_collision_rate"] == pytest.approx(0.866, abs=1e-3)
    # time: c never finished under pem, so only a and b are timed: too few for a rank
    assert level["spearman_time_to_finish"] is None
    assert level["distinct_tracks_collision_rates"] == 2


def test_validate_resumes_only_the_missing_jobs(tmp_path, monkeypatch, capsys):
    out = tmp_path / "v.json"
    calls = []
    real = validate.run_job

    def counting(policy, scenario, mode, *rest, **kw):
        calls.append((policy, mode))
        return real(policy, scenario, mode, *rest, **kw)

    monkeypatch.setattr(validate, "run_job", counting)
    base = ["pem", "validate", "--scenarios", "head_on_approach", "--episodes", "1",
            "--modes", "ground_truth,pem", "--json", str(out), "--quiet"]
    assert cli_main([*base, "--policies", "always_go"]) == 0
    assert sorted(calls) == [("always_go", "ground_truth"), ("always_go", "pem")]
    first = json.loads(out.read_text())
    calls.clear()
    assert cli_main([*base, "--policies", "always_go,stop_if_in_path"]) == 0
    assert sorted(calls) == [("stop_if_in_path", "ground_truth"), ("stop_if_in_path", "pem")]
    again = json.loads(out.read_text())
    assert again["results"]["always_go|head_on_approach|pem"] == \
        first["results"]["always_go|head_on_approach|pem"]
    assert [r["policy"] for r in again["rows"]] == ["always_go", "stop_if_in_path"]
    # no tracks mode asked: nothing to compare pem with, so no policy is pooled
    assert again["policy_level"]["per_policy"]["stop_if_in_path"] == {"scenarios": 0}
    assert again["policy_level"]["compared_policies"] == 0
    # other settings into the same file: refused (exit 2), the file kept as it was
    capsys.readouterr()
    assert cli_main([*base[:5], "2", *base[6:], "--policies", "always_go"]) == 2
    assert "differs in episodes" in capsys.readouterr().err
    assert json.loads(out.read_text()) == again


@pytest.mark.slow
def test_validate_on_two_workers_equals_one(tmp_path):
    args = ["pem", "validate", "--policies", "always_go,stop_until_clear", "--scenarios",
            "head_on_approach", "--episodes", "1", "--modes", "ground_truth,pem", "--quiet"]
    assert cli_main([*args, "--json", str(tmp_path / "one.json")]) == 0
    assert cli_main([*args, "--json", str(tmp_path / "two.json"), "--workers", "2"]) == 0
    one, two = (json.loads((tmp_path / f"{n}.json").read_text()) for n in ("one", "two"))
    assert one["results"] == two["results"] and one["rows"] == two["rows"]


def test_a_refitted_model_reuses_the_jobs_that_do_not_read_it(tmp_path, monkeypatch,
                                                              capsys):
    old, new = tmp_path / "old.json", tmp_path / "new.json"
    refit = tmp_path / "refit.json"
    from paddysim.pem.model import DEFAULT_FILE

    model = json.loads(DEFAULT_FILE.read_text())
    model["fitted_from"]["runs"].append("runs/another")  # other bytes, the same behaviour
    refit.write_text(json.dumps(model))
    calls = []
    real = validate.run_job

    def counting(policy, scenario, mode, *rest, **kw):
        calls.append(mode)
        return real(policy, scenario, mode, *rest, **kw)

    monkeypatch.setattr(validate, "run_job", counting)
    base = ["pem", "validate", "--scenarios", "head_on_approach", "--episodes", "1",
            "--modes", "ground_truth,pem", "--policies", "always_go", "--quiet"]
    assert cli_main([*base, "--json", str(old)]) == 0
    calls.clear()
    assert cli_main([*base, "--model", str(refit), "--reuse", str(old),
                     "--json", str(new)]) == 0
    assert calls == ["pem"]  # the ground-truth job came from old.json
    first, second = json.loads(old.read_text()), json.loads(new.read_text())
    key = "always_go|head_on_approach|ground_truth"
    assert second["results"][key] == first["results"][key]
    assert second["fingerprint"]["model_sha256"] != first["fingerprint"]["model_sha256"]
    # a validation of other settings is not reused: exit 2, nothing written
    capsys.readouterr()
    assert cli_main([*base[:5], "2", *base[6:], "--reuse", str(old),
                     "--json", str(tmp_path / "other.json")]) == 2
    assert "--reuse" in capsys.readouterr().err and not (tmp_path / "other.json").exists()
