"""The box bottom of bodies cut by the image's bottom edge (``box_border``): its fit from
run folders, its look-up, the sampler's use of it and the checks of a file's section."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from paddysim.pem import bins
from paddysim.pem.border import LEVELS, MIN_SAMPLES, BorderTable, bottom_share, fit_border
from paddysim.pem.fit import fit
from paddysim.pem.model import PerceptionErrorModel
from paddysim.pem.sampler import _State, cut_bottom
from perception.errors import InputError

H = 1.3  # m, camera height of the hand-made run


def _cut_run(tmp_path, frames: int = 30):
    """A run of one person 1.2 m from the camera whose amodal box runs 120 px past the
    image bottom (480 px), tracked with a bottom at 400 px (odd frames) or 480 px (even
    frames), and one person far off, wholly inside the image."""
    d = tmp_path / "cut"
    d.mkdir()
    (d / "scenario.yaml").write_text(yaml.safe_dump(
        {"camera": {"rate": 10.0, "mount_height": H, "width": 640, "height": 480}}))
    gt, det, trk = [], [], []
    for f in range(1, frames + 1):
        near, far = [250, 100, 390, 600], [400, 150, 420, 200]
        bottom = 400 if f % 2 else 480
        for aid, amodal, visible, track, dist in (
                (1, near, [250, 100, 390, 480], [250, 102, 390, bottom], np.hypot(1.2, H)),
                (2, far, far, far, np.hypot(12.0, H))):
            gt.append(json.dumps({"frame": f, "actor_id": aid, "class_name": "person",
                                  "visible_box": visible, "amodal_box": amodal,
                                  "visibility": 0.8 if aid == 1 else 1.0,
                                  "truncation": 0.2 if aid == 1 else 0.0,
                                  "distance": dist, "posture": "walk"}))
            det.append(f"{f},-1,{visible[0]},{visible[1]},{visible[2] - visible[0]},"
                       f"{visible[3] - visible[1]},0.9,-1,-1,-1")
            trk.append(f"{f},{aid},{track[0]},{track[1]},{track[2] - track[0]},"
                       f"{track[3] - track[1]},1,-1,-1,-1")
    (d / "gt.jsonl").write_text("\n".join(gt) + "\n")
    (d / "det.txt").write_text("\n".join(det) + "\n")
    (d / "tracks.txt").write_text("\n".join(trk) + "\n")
    return d


def test_bottom_share_only_for_a_reference_past_the_image_bottom():
    assert bottom_share([0, 100, 50, 600], [0, 100, 50, 432], 480) == pytest.approx(0.9)
    assert bottom_share([0, 100, 50, 600], [0, 100, 50, 500], 480) == 1.0  # clipped
    assert bottom_share([0, 100, 50, 470], [0, 100, 50, 470], 480) is None
    assert bottom_share(None, [0, 100, 50, 470], 480) is None


def test_fit_keeps_quantiles_pools_sparse_bins_and_backs_off_a_sparse_class():
    samples = [("person", 5, 0.5 + 0.5 * k / 29) for k in range(30)]  # 0.5 … 1.0, even
    samples += [("person", 4, 0.9)] * 3 + [("water_buffalo", 5, 0.7)] * 4
    section = fit_border(samples, n_bins=len(bins.RANGE_EDGES) - 1)
    cells = {(c["class"], c["range_bin"]): c for c in section["cells"]}
    assert set(cells) == {("person", 4), ("person", 5)}  # 4 buffalo samples: no cells
    own = cells[("person", 5)]
    assert own["samples"] == 30 and own["pooled_bins"] == [5, 5]
    assert own["quantiles"] == pytest.approx([0.5 + 0.5 * q for q in LEVELS], abs=1e-4)
    sparse = cells[("person", 4)]  # 3 samples: widened to bins 3..5 (33 samples)
    assert sparse["samples"] == 3 and sparse["pooled_bins"] == [3, 5]
    table = BorderTable(section)
    assert table.share("person", 5, 0.0) == pytest.approx(0.75, abs=1e-4)  # the median
    assert table.share("person", 5, 8.0) == pytest.approx(1.0, abs=1e-4)
    assert table.share("person", 5, -8.0) == pytest.approx(0.5, abs=1e-4)
    # a bin without a cell takes its class's nearest; the sparse class every sample
    assert table.share("person", 9, 0.0) == table.share("person", 5, 0.0)
    assert table.share("water_buffalo", 5, 8.0) == pytest.approx(1.0, abs=1e-4)
    assert section["all"]["samples"] == 37
    assert MIN_SAMPLES == 20


def test_fit_reads_cut_frames_from_runs_and_the_sampler_draws_from_them(tmp_path):
    data = fit([_cut_run(tmp_path)], border=True)
    section = data["box_border"]
    assert section["all"]["samples"] == 30  # the near person in every frame, not the far
    assert section["all"]["quantiles"][0] == pytest.approx(400 / 480, abs=1e-5)
    assert section["all"]["quantiles"][-1] == pytest.approx(1.0)
    model = PerceptionErrorModel(data)
    rb = bins.range_bin(1.2)
    state = _State()
    ref = (250.0, 100.0, 390.0, 600.0)
    state.noise = (0.0, 0.0, 0.0, -5.0)  # far below the median: the low end
    assert cut_bottom(model, state, ref, "person", 1.2, 480.0) == pytest.approx(400.0, abs=0.01)
    state.noise = (0.0, 0.0, 0.0, 5.0)
    assert cut_bottom(model, state, ref, "person", 1.2, 480.0) == pytest.approx(480.0)
    # a body that ends inside the image keeps the edge biases
    assert cut_bottom(model, state, (250.0, 100.0, 390.0, 470.0), "person", 1.2, 480.0) \
        is None
    assert model.border.quantiles("person", rb) is not None
    # a version 2 file without the section (the default fit) clips as before
    plain = fit([tmp_path / "cut"])
    assert "box_border" not in plain
    assert cut_bottom(PerceptionErrorModel(plain), state, ref, "person", 1.2, 480.0) is None


@pytest.mark.parametrize("edit, field", [
    (lambda b: b["cells"][0].__setitem__("quantiles", b["cells"][0]["quantiles"][::-1]),
     "box_border.cells[0]"),
    (lambda b: b.__setitem__("levels", [0.0, 0.5, 0.5, 1.0]), "box_border.levels"),
    (lambda b: b["cells"][0].__setitem__("range_bin", 99), "box_border.cells[0]"),
])
def test_a_bad_border_section_is_refused_naming_the_field(tmp_path, edit, field):
    data = fit([_cut_run(tmp_path)], border=True)
    data["box_border"]["cells"][0]["quantiles"][0] = 0.8  # distinct values to reverse
    edit(data["box_border"])
    with pytest.raises(InputError, match=field.replace("[", r"\[").replace("]", r"\]")):
        PerceptionErrorModel(data, "bad.json")


def test_the_env_draws_a_cut_bodys_box_bottom_from_the_section(tmp_path):
    """obs="pem" on the head-on approach with every quantile at 0.6: once the farmer's
    body runs past the image bottom, the box ends at 0.6 of the image height, not on
    its last row."""
    from paddysim.envs.geometry import camera_pose
    from paddysim.envs.paddy_avoid import PaddyAvoidEnv
    from paddysim.pem.sampler import cylinder_box

    data = fit([_cut_run(tmp_path)], border=True)
    for cell in data["box_border"]["cells"]:
        cell["quantiles"] = [0.6] * len(LEVELS)
    data["box_border"]["all"]["quantiles"] = [0.6] * len(LEVELS)
    path = tmp_path / "pem.json"
    path.write_text(json.dumps(data))
    assert PerceptionErrorModel.load(path).geometry is None  # the cylinder is the reference
    env = PaddyAvoidEnv(scenario="head_on_approach", obs="pem",
                        config={"perception": {"pem": str(path)}})
    env.reset(seed=1)
    cut = inside = 0
    for _ in range(140):
        _, _, done, truncated, _ = env.step(np.array([1.0, 0.0], np.float32))
        world, cam = env.world, env.world.camera_cfg
        pose = camera_pose(cam, world.machine.state.xy, world.machine.state.yaw)
        a = world.actors[0]
        box = cylinder_box(cam.intrinsics(), pose, a.motion.x, a.motion.y, 0.7 * a.radius,
                           a.height)
        tracks = env.observation_type.tracks
        if box is not None and tracks:
            if box[3] > cam.height:
                assert tracks[0].box[3] == pytest.approx(0.6 * cam.height)
                cut += 1
            else:
                inside += 1
        if done or truncated:
            break
    env.close()
    assert cut >= 1 and inside > 5


def test_pem_fit_writes_the_section_only_with_border(tmp_path):
    from paddysim.cli import main as cli_main

    run = _cut_run(tmp_path)
    for flag, present in (([], False), (["--border"], True)):
        out = tmp_path / f"pem{len(flag)}.json"
        assert cli_main(["pem", "fit", str(run), "--out", str(out), *flag]) == 0
        assert ("box_border" in json.loads(out.read_text())) is present


def test_pem_report_states_the_border_section(tmp_path):
    from paddysim.pem.report import summary

    data = fit([_cut_run(tmp_path)], border=True)
    text = summary(PerceptionErrorModel(data))
    assert "box border" in text and "from 30 tracked frames" in text
    # half the frames end on the last row, half at 400 / 480 px
    assert "p10 0.83, median 0.92, p90 1.00" in text
    assert "box border" not in summary(PerceptionErrorModel(fit([tmp_path / "cut"])))
