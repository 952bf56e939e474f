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
    model = PerceptionErrorModel.load()
    src = model.data["fitted_from"]
    assert len(src["runs"]) == 16 and src["frames"] >= 2000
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
