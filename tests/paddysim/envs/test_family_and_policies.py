"""The randomised family's train / held-out split, policy-file errors, train-policy."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from paddysim.cli import main as cli_main
from paddysim.envs import family
from paddysim.envs.paddy_avoid import PaddyAvoidEnv


def test_family_split_is_disjoint_and_deterministic():
    train = {family.split_seed(s, "train") for s in range(200)}
    held = {family.split_seed(s, "heldout") for s in range(200)}
    assert not train & held
    assert all(s % family.HELDOUT_EVERY == 0 for s in held)
    a, b = family.draw("encounters:train", 11), family.draw("encounters:train", 11)
    assert a.data == b.data
    assert all(actor["yield"] for actor in a.data["actors"])


def test_family_env_draws_a_new_scenario_per_episode():
    env = PaddyAvoidEnv(scenario="encounters:heldout")
    starts = set()
    for seed in range(4):
        _, info = env.reset(seed=seed)
        starts.add(tuple(np.round(info["ground_truth"][0]["xy"], 3)))
    env.close()
    assert len(starts) == 4


def test_bad_family_split_and_bad_policy_file(tmp_path, capsys):
    assert cli_main(["eval-policy", "stop_if_in_path", "--scenario", "encounters:test",
                     "--episodes", "1", "--no-gap"]) == 2
    fake = tmp_path / "policy.zip"
    fake.write_text("not a zip")
    assert cli_main(["eval-policy", str(fake), "--scenario", "head_on_approach",
                     "--episodes", "1", "--no-gap"]) == 2
    err = capsys.readouterr().err
    assert "policy.zip: not a policy zip" in err and "Traceback" not in err


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None,
                    reason="needs the rl extra (stable-baselines3)")
def test_train_policy_writes_a_policy_that_eval_policy_reads(tmp_path):
    out = tmp_path / "ppo"
    args = ["train-policy", "--obs", "pem", "--scenarios", "head_on_approach", "--steps",
            "300", "--checkpoint-every", "200", "--set", "action=discrete", "--out", str(out),
            "--quiet"]
    assert cli_main(args) == 0
    for name in ("policy.zip", "learning_curve.png", "train.json", "episodes.csv"):
        assert (out / name).is_file()
    assert cli_main([*args[:-3], "--steps", "1500", "--out", str(out), "--resume",
                     "--quiet"]) == 0  # resumes from its checkpoint
    assert cli_main(["eval-policy", str(out / "policy.zip"), "--scenario", "head_on_approach",
                     "--episodes", "2", "--obs", "pem", "--no-gap", "--quiet"]) == 0
