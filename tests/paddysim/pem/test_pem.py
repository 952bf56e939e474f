"""The perception error model: a hand-made run gives the hand-computed figures; bad files
are clear errors; obs="pem" has the tracks layout, is deterministic and fast."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from paddysim.cli import main as cli_main
from paddysim.envs.paddy_avoid import PaddyAvoidEnv
from paddysim.pem import bins
from paddysim.pem.fit import fit
from paddysim.pem.model import PerceptionErrorModel
from perception.errors import InputError

BOX = [100.0, 100.0, 140.0, 200.0]


def _run_dir(tmp_path, detected: list[bool], tracked: list[bool], distance=6.0):
    """One person at ``distance`` m from the camera for len(detected) frames."""
    d = tmp_path / "run"
    d.mkdir()
    (d / "scenario.yaml").write_text(yaml.safe_dump(
        {"camera": {"rate": 10.0, "mount_height": 1.3, "width": 640, "height": 480}}))
    gt, det, trk = [], [], []
    for f, (is_det, is_trk) in enumerate(zip(detected, tracked, strict=True), 1):
        gt.append(json.dumps({"frame": f, "actor_id": 1, "class_name": "person",
                              "visible_box": BOX, "amodal_box": BOX, "visibility": 0.9,
                              "distance": distance, "posture": "walk"}))
        if is_det:
            det.append(f"{f},-1,101,100,40,100,0.9,-1,-1,-1")
        if is_trk:
            trk.append(f"{f},7,104,100,40,100,1,-1,-1,-1")
    (d / "gt.jsonl").write_text("\n".join(gt) + "\n")
    (d / "det.txt").write_text("\n".join(det) + "\n")
    (d / "tracks.txt").write_text("\n".join(trk) + "\n")
    return d


def test_fit_gives_the_hand_computed_figures(tmp_path):
    detected = [True, True, True, False, True, True, False, True]  # 6 of 8
    tracked = [False, False, True, True, True, True, False, True]
    m = fit([_run_dir(tmp_path, detected, tracked)])
    rb = bins.range_bin(np.sqrt(6.0 ** 2 - 1.3 ** 2))
    (cell,) = m["detection"]["cells"]
    assert (cell["trials"], cell["hits"], cell["range_bin"]) == (8, 6, rb)
    model = PerceptionErrorModel(m)
    assert model.p_detect("person", "walk", 5.8, 0.9) == pytest.approx(0.75)
    # unknown class / posture back off to the pooled cell
    assert model.p_detect("water_buffalo", "graze", 5.8, 0.9) == pytest.approx(0.75)
    tr = m["tracking"]
    # first detected frame 1, first tracked frame 3: a delay of 2 frames
    assert tr["confirmation_delay_frames"] == {"values": [2], "counts": [1]}
    # tracked at t-1 and detected at t: 4→5 and 5→6, both still tracked → 0 losses of 2;
    # tracked and detected at t-1, missed at t: 3→4 (still tracked) and 6→7 (not) → 1 of 2
    assert tr["loss_events"] == [0, 2]
    assert tr["coast_events"] == [1, 2]
    # box noise: the track's centre is 4 px right of the truth's on a 40 px box
    assert m["box_noise"]["mean"][0] == pytest.approx(4 / 40, abs=1e-4)
    assert m["tracked"]["hits"][rb] == 5 and m["tracked"]["trials"][rb] == 8


def test_bad_model_files_are_clear_errors(tmp_path):
    bad = tmp_path / "pem.json"
    bad.write_text("{}")
    with pytest.raises(InputError, match=r"pem.json: field format"):
        PerceptionErrorModel.load(bad)
    good = json.loads(open(PerceptionErrorModel.load().source).read())
    del good["box_noise"]["rho"]
    bad.write_text(json.dumps(good))
    with pytest.raises(InputError, match=r"field box_noise.rho is missing"):
        PerceptionErrorModel.load(bad)
    assert cli_main(["pem", "report", str(bad)]) == 2


def test_pem_env_has_the_tracks_layout_and_is_deterministic():
    def rollout():
        env = PaddyAvoidEnv(scenario="head_on_approach", obs="pem")
        obs, _ = env.reset(seed=4)
        assert env.observation_space.contains(obs)
        seq = []
        for _ in range(120):
            obs, *_ = env.step(np.array([0.0, 0.0], np.float32))
            seq.append(obs["obstacles"].copy())
        env.close()
        return np.array(seq)

    a, b = rollout(), rollout()
    assert a.tobytes() == b.tobytes()
    assert a[:, 0, 0].mean() > 0.5  # the approaching farmer is tracked most of the time


def test_pem_env_never_renders(monkeypatch):
    """obs="pem" is the fast mode because it samples tracks from the error model instead
    of rendering and detecting: no camera frame is drawn in 200 steps. (Its speed is a
    benchmark figure: ``paddysim bench env`` reports ``pem.steps_per_s``.)"""
    import paddysim.sensors.camera as camera_module

    def no_render(*args, **kwargs):
        raise AssertionError("obs='pem' rendered a camera frame")

    monkeypatch.setattr(camera_module.p, "getCameraImage", no_render)
    env = PaddyAvoidEnv(scenario="crossing_farmer", obs="pem")
    obs, _ = env.reset(seed=0)
    action = np.array([env.cruise_speed, 0.0], np.float32)
    for _ in range(200):
        obs, _, term, trunc, _ = env.step(action)
        if term or trunc:
            obs, _ = env.reset()
    assert env.observation_space.contains(obs)
    env.close()
