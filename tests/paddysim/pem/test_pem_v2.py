"""Version 2 of the perception error model: box-edge biases by class and range, the miss
chain, the distances of the per-variable validation, the visibility stand-in and the
loading of version 1 and 2 files — each on hand-made data with hand-computed figures."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from paddysim.cli import main as cli_main
from paddysim.pem import bins, chain, distances
from paddysim.pem.edges import GeometryTable, edge_errors, undo_offsets
from paddysim.pem.fit import fit
from paddysim.pem.model import PerceptionErrorModel
from paddysim.pem.visibility import stand_in
from perception.errors import InputError

H = 1.3  # m, camera height of the hand-made runs


def _run(tmp_path, name: str, actors: list[dict], frames: int):
    """A run folder: each actor {id, class, distance, box, offsets (x1, y1, x2, y2 px added
    to the track box), detected (frame → bool, default all)} in every frame."""
    d = tmp_path / name
    d.mkdir()
    (d / "scenario.yaml").write_text(yaml.safe_dump(
        {"camera": {"rate": 10.0, "mount_height": H, "width": 640, "height": 480}}))
    gt, det, trk = [], [], []
    for f in range(1, frames + 1):
        for a in actors:
            b = a["box"]
            gt.append(json.dumps({"frame": f, "actor_id": a["id"], "class_name": a["class"],
                                  "visible_box": b, "amodal_box": b, "visibility": 0.9,
                                  "truncation": 0.0, "distance": a["distance"],
                                  "posture": "walk"}))
            if a.get("detected", lambda f: True)(f):
                det.append(f"{f},-1,{b[0]},{b[1]},{b[2] - b[0]},{b[3] - b[1]},0.9,-1,-1,-1")
            o = a["offsets"]
            t = [b[0] + o[0], b[1] + o[1], b[2] + o[2], b[3] + o[3]]
            trk.append(f"{f},{a['id']},{t[0]},{t[1]},{t[2] - t[0]},{t[3] - t[1]},1,-1,-1,-1")
    (d / "gt.jsonl").write_text("\n".join(gt) + "\n")
    (d / "det.txt").write_text("\n".join(det) + "\n")
    (d / "tracks.txt").write_text("\n".join(trk) + "\n")
    return d


def _two_actor_run(tmp_path, name="run", frames=30):
    near = {"id": 1, "class": "person", "distance": np.hypot(3.5, H), "box": [100, 100, 140, 300],
            "offsets": [2, 10, -2, -20]}  # bottom 20 px above on a 200 px box: -0.1
    far = {"id": 2, "class": "person", "distance": np.hypot(12.0, H),
           "box": [400, 150, 420, 200], "offsets": [1, 0, 1, 0]}
    return _run(tmp_path, name, [near, far], frames)


def test_edge_bias_fit_recovers_known_offsets_by_range(tmp_path):
    m = fit([_two_actor_run(tmp_path)])
    assert m["version"] == 2
    cells = {c["range_bin"]: c for c in m["box_bias"]["cells"]}
    near, far = cells[bins.range_bin(3.5)], cells[bins.range_bin(12.0)]
    assert near["samples"] == far["samples"] == 30
    assert near["mean"] == pytest.approx([2 / 40, 10 / 200, -2 / 40, -20 / 200], abs=1e-5)
    assert far["mean"] == pytest.approx([1 / 20, 0.0, 1 / 20, 0.0], abs=1e-5)
    assert near["std"] == pytest.approx([0.0] * 4, abs=1e-6)
    model = PerceptionErrorModel(m)
    mean, _ = model.edges.lookup("person", bins.range_bin(3.5))
    assert mean[3] == pytest.approx(-0.1, abs=1e-5)
    # a bin without data backs off to the class's pooled figures (60 samples)
    mean, _ = model.edges.lookup("person", bins.range_bin(30.0))
    assert mean[3] == pytest.approx(-0.05, abs=1e-5)
    # a class without its own cells takes the range bin pooled over classes
    mean, _ = model.edges.lookup("water_buffalo", bins.range_bin(3.5))
    assert mean[3] == pytest.approx(-0.1, abs=1e-5)


def test_edge_errors_and_their_inverse():
    ref = (100.0, 50.0, 140.0, 250.0)
    box = (104.0, 40.0, 150.0, 230.0)
    e = edge_errors(ref, box)
    assert e == pytest.approx((0.1, -0.05, 0.25, -0.1))
    assert undo_offsets(box, e) == pytest.approx(ref)
    g = GeometryTable({"min_samples": 2, "cells": [
        {"class": "person", "range_bin": 3, "samples": 5, "mean": [0.1, 0, 0, 0]},
        {"class": "person", "range_bin": 9, "samples": 5, "mean": [0.2, 0, 0, 0]},
        {"class": "person", "range_bin": 5, "samples": 1, "mean": [9, 9, 9, 9]}]})
    assert g.lookup("person", 5)[0] == 0.1  # nearest bin with samples (3 and 9 tie: 3 < 9)
    assert g.lookup("person", 8)[0] == 0.2
    assert g.lookup("water_buffalo", 3) == [0.0] * 4
    # before the blind zone's bin no correction; a degenerate offset (> 0.5) is not used
    g = GeometryTable({"min_samples": 1, "cells": [
        {"class": "person", "range_bin": 3, "samples": 5, "mean": [0.1, 0, 0, 0]},
        {"class": "person", "range_bin": 6, "samples": 5, "mean": [0, 0, 0, 0.2]},
        {"class": "person", "range_bin": 7, "samples": 5, "mean": [0, 0, 0, 3.0]}]},
        first_bin=5)
    assert g.lookup("person", 3) == [0.0] * 4
    assert g.lookup("person", 7) == [0, 0, 0, 0.2]


def test_miss_chain_counts_and_persistence():
    hits = [True, True, False, False, True, True, True, False, True]
    out = chain.count_transitions([([4] * len(hits), hits)], n_bins=6)
    # after a hit: 1→1, 1→0, 1→1, 1→1, 1→0 (5, 2 misses); after a miss: 0→0, 0→1, 0→1
    assert (out["after_hit"][4], out["miss_after_hit"][4]) == (5, 2)
    assert (out["after_miss"][4], out["hit_after_miss"][4]) == (3, 2)
    out["min_opportunities"] = 3
    per_bin, pooled = chain.persistence(out)
    assert pooled == pytest.approx(1 - 2 / 5 - 2 / 3 if 1 - 2 / 5 - 2 / 3 > 0 else 0.0)
    assert per_bin[0] == pooled  # no data: the pooled value


def test_miss_chain_sampling_reproduces_transition_rates():
    a, b = 0.1, 0.3  # P(miss | hit), P(hit | miss)
    p, lam = b / (a + b), 1 - a - b  # the stationary hit rate and persistence
    rng = np.random.default_rng(5)
    prev, seq = None, []
    for u in rng.random(200_000):
        prev = bool(u < chain.p_hit(p, lam, prev))
        seq.append(prev)
    s = np.array(seq)
    out = chain.count_transitions([([0] * len(s), s.tolist())], n_bins=1)
    assert out["miss_after_hit"][0] / out["after_hit"][0] == pytest.approx(a, abs=0.005)
    assert out["hit_after_miss"][0] / out["after_miss"][0] == pytest.approx(b, abs=0.01)
    assert s.mean() == pytest.approx(p, abs=0.01)
    assert chain.persistence(out)[1] == pytest.approx(lam, abs=0.015)


def test_ks_and_wasserstein_on_known_distributions():
    a = np.array([0.0, 1.0, 2.0, 3.0])
    assert distances.ks(a, a + 0.5) == pytest.approx(0.25)
    assert distances.wasserstein(a, a + 0.5) == pytest.approx(0.5)
    assert distances.ks(a, a) == 0.0
    assert distances.ks([0, 0, 1, 1], [0, 1, 1, 1]) == pytest.approx(0.25)  # 0/1 samples
    rng = np.random.default_rng(0)
    x, y = rng.standard_normal(50_000), rng.standard_normal(50_000) + 0.5
    # sup |Phi(t) - Phi(t - 0.5)| = 2 Phi(0.25) - 1 = 0.1974
    assert distances.ks(x, y) == pytest.approx(0.1974, abs=0.01)
    assert distances.wasserstein(x, y) == pytest.approx(0.5, abs=0.02)
    assert np.isnan(distances.ks([], [1.0]))


def test_noise_floor_halves_are_balanced_and_disjoint():
    groups, sizes = list(range(10)), [10, 1, 1, 1, 1, 1, 1, 1, 1, 2]
    one, two = distances.halves(groups, sizes, seed=3)
    assert one | two == set(groups) and not one & two
    n1, n2 = sum(sizes[g] for g in one), sum(sizes[g] for g in two)
    assert abs(n1 - n2) <= 10
    # two halves of the same distribution: KS near the sampling floor
    rng = np.random.default_rng(1)
    vals = {g: rng.standard_normal(400) for g in range(20)}
    one, two = distances.halves(list(vals), [400] * 20, seed=0)
    h1 = np.concatenate([vals[g] for g in one])
    h2 = np.concatenate([vals[g] for g in two])
    assert len(h1) == len(h2) == 4000
    assert distances.ks(h1, h2) < 0.04


def test_visibility_stand_in_occlusion_and_image_border():
    far = (100.0, 100.0, 200.0, 300.0)
    near = (150.0, 0.0, 400.0, 480.0)  # covers the right half of the far box
    vis = stand_in([far, near, None], [10.0, 3.0, 5.0], 640, 480)
    assert vis[0] == pytest.approx(0.5)
    assert vis[1] == pytest.approx(1.0)  # nothing nearer
    assert vis[2] == 0.0
    # half outside the image, nothing in front
    assert stand_in([(-50.0, 0.0, 50.0, 100.0)], [4.0], 640, 480)[0] == pytest.approx(0.5)


def test_version_1_and_2_files_load_and_other_versions_are_refused(tmp_path):
    v1 = PerceptionErrorModel.load()  # the shipped model, until it is refitted
    assert v1.version in (1, 2)
    data = fit([_two_actor_run(tmp_path)])
    v2 = PerceptionErrorModel(data)
    assert v2.version == 2 and v2.edges is not None and v2.miss_lam is not None
    old = json.loads(json.dumps(data))
    old["version"] = 1
    assert PerceptionErrorModel(old).edges is None  # v1: the v2 parts are ignored
    bad = tmp_path / "pem.json"
    for version in (3, "2", True):
        bad.write_text(json.dumps({**data, "version": version}))
        with pytest.raises(InputError, match=r"field version .* not one this paddysim reads"):
            PerceptionErrorModel.load(bad)
    broken = json.loads(json.dumps(data))
    broken["box_bias"]["cells"][0]["std"] = [-1, 0, 0, 0]
    bad.write_text(json.dumps(broken))
    with pytest.raises(InputError, match=r"box_bias.cells\[0\]"):
        PerceptionErrorModel.load(bad)
    broken = json.loads(json.dumps(data))
    broken["miss_chain"]["miss_after_hit"][0] = 10 ** 6
    bad.write_text(json.dumps(broken))
    with pytest.raises(InputError, match=r"miss_chain"):
        PerceptionErrorModel.load(bad)
    assert cli_main(["pem", "report", str(bad)]) == 2


def test_the_env_applies_the_fitted_edge_biases(tmp_path):
    """obs="pem" with a version 2 model: each sampled box is the projected cylinder with
    the class and range bin's edge offsets (zero spread here, so exactly the means)."""
    import math

    from paddysim.envs.geometry import camera_pose
    from paddysim.envs.paddy_avoid import PaddyAvoidEnv
    from paddysim.pem.sampler import cylinder_box

    path = tmp_path / "pem.json"
    path.write_text(json.dumps(fit([_two_actor_run(tmp_path)])))
    model = PerceptionErrorModel.load(path)
    env = PaddyAvoidEnv(scenario="head_on_approach", obs="pem",
                        config={"perception": {"pem": str(path)}})
    env.reset(seed=1)
    checked = 0
    for _ in range(60):
        env.step(np.array([1.0, 0.0], np.float32))
        world, cam = env.world, env.world.camera_cfg
        pose = camera_pose(cam, world.machine.state.xy, world.machine.state.yaw)
        by_class = {t.class_id: t for t in env.observation_type.tracks}
        for a in world.actors:
            t = by_class.get(0 if a.class_name == "person" else 1)
            box = cylinder_box(cam.intrinsics(), pose, a.motion.x, a.motion.y, 0.7 * a.radius,
                               a.height)
            if t is None or box is None or box[3] >= cam.height or box[1] <= 0:
                continue
            r = math.hypot(a.motion.x - pose[0, 3], a.motion.y - pose[1, 3])
            mean, std = model.edges.lookup(a.class_name, bins.range_bin(r))
            if max(std) > 0:  # a backed-off cell pools two means: it has a spread
                continue
            h = box[3] - box[1]
            assert t.box[3] == pytest.approx(box[3] + mean[3] * h, abs=1e-6)
            assert t.box[1] == pytest.approx(box[1] + mean[1] * h, abs=1e-6)
            checked += 1
    env.close()
    assert checked > 5


def test_per_variable_validation_on_held_out_runs(tmp_path, capsys):
    fit_dir = _two_actor_run(tmp_path, "fit", frames=40)
    held = _two_actor_run(tmp_path, "held", frames=40)
    model = tmp_path / "pem.json"
    assert cli_main(["pem", "fit", str(fit_dir), "--out", str(model)]) == 0
    out = tmp_path / "pv.json"
    assert cli_main(["pem", "validate", "--per-variable", str(held), "--model", str(model),
                     "--json", str(out), "--markdown", str(tmp_path / "pv.md")]) == 0
    report = json.loads(out.read_text())
    rows = {(r["quantity"], r["range_m"][0]): r for r in report["rows"]}
    # every frame detected on both sides (the model's hit rate is 1): identical samples
    det = rows[("detected", 2.0)]
    assert det["n_real"] == det["n_pem"] == 40 and det["ks"] == 0.0
    # the edge biases are the fitted ones with zero spread: pem = real exactly
    assert rows[("edge_y2", 2.0)]["ks"] == 0.0
    assert rows[("edge_y2", 2.0)]["mean_pem"] == pytest.approx(-0.1, abs=1e-4)
    assert all(r["passes"] is None for r in report["rows"])  # under 400 samples a side
    assert (tmp_path / "pv.png").exists() and "KS(real, real)" in (tmp_path / "pv.md").read_text()
    # a run the model was fitted from is refused
    assert cli_main(["pem", "validate", "--per-variable", str(fit_dir), "--model",
                     str(model)]) == 2
    assert "were used to fit" in capsys.readouterr().err


def test_geometry_check_summary_and_fit_option(tmp_path, capsys):
    from paddysim.pem.visibility_check import summarise

    amodal, cyl = [100.0, 100.0, 140.0, 300.0], [96.0, 80.0, 144.0, 310.0]
    rows = [{"class": "person", "range_m": 3.5, "rendered": 0.5, "stand_in": 0.6,
             "in_image": 1.0, "truncation": 0.0, "amodal": amodal, "cylinder": cyl}] * 3
    s = summarise(rows)
    assert s["stand_in"]["bias"] == pytest.approx(0.1) and s["in_image"]["mae"] == 0.5
    (cell,) = s["geometry"]["cells"]
    assert cell["range_bin"] == bins.range_bin(3.5) and cell["samples"] == 3
    assert cell["mean"] == pytest.approx([-0.1, -0.1, 0.1, 0.05])
    check = tmp_path / "check.json"
    check.write_text(json.dumps(s))
    run = _two_actor_run(tmp_path)
    out = tmp_path / "pem.json"
    assert cli_main(["pem", "fit", str(run), "--geometry", str(check), "--out", str(out)]) == 0
    model = PerceptionErrorModel.load(out)
    # the sampler's cylinder box mapped back onto the amodal box it stands for
    g = model.geometry.lookup("person", bins.range_bin(3.5))
    assert undo_offsets(cyl, g) == pytest.approx(amodal)
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    out2 = tmp_path / "pem2.json"
    assert cli_main(["pem", "fit", str(run), "--geometry", str(bad), "--out", str(out2)]) == 2
    assert "field geometry is missing" in capsys.readouterr().err and not out2.exists()
