"""`make models` refits the error model on the stack it just made, after it, and validates
it only on what the fit never saw."""

from __future__ import annotations

import yaml

from experiments.models import (
    PEM_CUT_SCENES,
    PEM_EPISODES,
    PEM_HELDOUT_SEED,
    PEM_NEAR_SCENE,
    PEM_NEAR_SEEDS,
    PEM_SCENES,
    SHIPPED_PEM,
    ship,
    steps,
)


def test_the_fit_follows_its_runs_and_the_validation_uses_held_out_runs(tmp_path):
    data = tmp_path / "data"
    chain = steps(data)
    names = list(chain)
    weights = str(data / "yolov3-paddy-lite-43" / "best.pt")
    encoder = str(data / "encoder-small" / "encoder.pt")  # the shipped default encoder
    fit_runs = [f"pem-run-fit-{s}" for s in PEM_SCENES]
    assert {step for step, _ in SHIPPED_PEM.values()} <= set(chain)
    # every run of the stack comes after the steps that make its detector and encoder
    near = [f"pem-run-fit-{PEM_NEAR_SCENE}-s{seed}" for seed in PEM_NEAR_SEEDS]
    cut = [f"pem-run-fit-{name.rsplit('/', 1)[-1][:-5]}" for name in PEM_CUT_SCENES]
    assert len(cut) >= 8
    for run in (*fit_runs, *near, *cut, *(f"pem-run-heldout-{s}" for s in PEM_SCENES)):
        assert names.index(run) > names.index("paddy-lite-43")
        assert names.index(run) > names.index("int8-43")  # precision auto runs it
        assert names.index(run) > names.index("encoder-small")
        cmd = chain[run]
        assert cmd[cmd.index("--weights") + 1] == weights
        assert f"encoder.weights={encoder}" in cmd
    near_runs = [f"pem-run-fit-{PEM_NEAR_SCENE}-s{seed}" for seed in PEM_NEAR_SEEDS]
    assert names.index("pem-fit") > max(names.index(r) for r in (*fit_runs, *near_runs, *cut))
    fit_dirs = {a for a in chain["pem-fit"] if "/pem/fit/" in a}
    held_dirs = {a for a in chain["pem-validate-variables"] if a.endswith("-s21")}
    assert len(held_dirs) == len(PEM_SCENES) and not fit_dirs & held_dirs
    assert len(fit_dirs) == len(PEM_SCENES) + len(PEM_NEAR_SEEDS) + len(cut)
    # the near-range fits use none of the policy validation's seeds (0 … episodes - 1)
    assert min(PEM_NEAR_SEEDS) >= PEM_EPISODES and PEM_HELDOUT_SEED not in PEM_NEAR_SEEDS
    # nor do the cut-body scenes, which run at their files' own seeds
    for path in PEM_CUT_SCENES:
        with open(path, encoding="utf-8") as fh:
            seed = yaml.safe_load(fh)["seed"]
        assert seed >= PEM_EPISODES and seed != PEM_HELDOUT_SEED
    policies = chain["pem-validate-policies"]
    assert f"perception.detector.weights={weights}" in policies
    assert policies[policies.index("--policies") + 1].count(",") + 1 >= 8


def test_the_error_model_ships_into_assets_pem(tmp_path):
    data, out = tmp_path / "data", tmp_path / "assets" / "models"
    (data / "pem").mkdir(parents=True)
    (data / "pem" / "pem-v2.json").write_text("{}")
    copied = ship(data, out, {"pem-fit": {}})
    assert copied == ["pem-v2.json"]
    assert (tmp_path / "assets" / "pem" / "pem-v2.json").read_text() == "{}"
