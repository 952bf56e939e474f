"""Ego-motion transform from the camera pose, camera jitter, ``suite --compare`` parsing
and table, and the pipeline's tracker variants."""

from __future__ import annotations

import math

import numpy as np
import pytest

from paddysim.evaluation import compare
from paddysim.loop import pipeline
from paddysim.sensors.ego_motion import image_transform
from paddysim.util.rng import stream
from paddysim.world.jitter import CameraJitter
from perception.errors import InputError
from perception.tracking.ego_motion import warp_points

K = np.array([[533.0, 0.0, 320.0], [0.0, 533.0, 240.0], [0.0, 0.0, 1.0]])


def _pose(yaw: float = 0.0, pitch: float = 0.0) -> np.ndarray:
    """world_from_camera: OpenCV axes, looking along world x, turned by yaw about z and
    rotated by pitch about the camera's x axis (positive: the optical axis tilts up)."""
    base = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # x r, y d, z f
    c, s = math.cos(yaw), math.sin(yaw)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    cp, sp = math.cos(pitch), math.sin(pitch)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]])
    pose = np.eye(4)
    pose[:3, :3] = rz @ base @ rx
    return pose


def test_turn_left_moves_the_image_right() -> None:
    yaw = math.radians(2.0)  # the machine turns left (counter-clockwise seen from above)
    h = image_transform(K, _pose(0.0), _pose(yaw))
    centre = warp_points(h, np.array([[320.0, 240.0]]))[0]
    assert centre[0] == pytest.approx(320.0 + 533.0 * math.tan(yaw), abs=1e-6)
    assert centre[1] == pytest.approx(240.0, abs=1e-6)


def test_pitch_up_moves_the_image_down() -> None:
    pitch = math.radians(1.0)
    h = image_transform(K, _pose(), _pose(pitch=pitch))
    centre = warp_points(h, np.array([[320.0, 240.0]]))[0]
    assert centre[1] == pytest.approx(240.0 + 533.0 * math.tan(pitch), abs=1e-6)
    assert centre[0] == pytest.approx(320.0, abs=1e-6)
    assert np.allclose(image_transform(K, _pose(0.3), _pose(0.3)), np.eye(3))


def test_jitter_is_seeded_smooth_and_scaled() -> None:
    a = CameraJitter(1.5, 1.0, stream(3, "camera-jitter"))
    b = CameraJitter(1.5, 1.0, stream(3, "camera-jitter"))
    t = np.arange(0.0, 60.0, 0.02)
    pa = np.array([a.angles(x) for x in t])
    assert np.array_equal(pa, np.array([b.angles(x) for x in t]))
    rms = np.degrees(np.sqrt(np.mean(pa ** 2, axis=0)))
    assert rms == pytest.approx([1.5, 1.0], rel=0.2)
    assert np.allclose(a.rotation(1.0) @ a.rotation(1.0).T, np.eye(3))
    assert not CameraJitter(0.0, 0.0, stream(3, "x")).active


def test_compare_parsing() -> None:
    base = pipeline.default_config()
    key, values = compare.parse_compare("tracker.kind=deepsort,sort", base)
    assert key == "tracker.kind" and values == ["deepsort", "sort"]
    assert compare.parse_compare("tracker.max_age=15,30", base)[1] == [15, 30]
    with pytest.raises(InputError, match="unknown setting"):
        compare.parse_compare("tracker.nope=1,2", base)
    with pytest.raises(InputError, match="KEY=v1,v2"):
        compare.parse_compare("tracker.kind", base)


def test_compare_markdown() -> None:
    data = {"columns": ["IDSW", "IDF1"], "rows": [
        {"scenario": "s", "setting": "k=a", "IDSW": 1, "IDF1": 0.9, "error": None},
        {"scenario": "s", "setting": "k=b", "IDSW": None, "IDF1": None, "error": "boom"}],
        "totals": [{"setting": "k=a", "combined": {"IDSW": 1, "IDF1": 0.9},
                    "mean of scenarios": {"IDSW": 1.0, "IDF1": 0.9}}]}
    md = compare.markdown(data).splitlines()
    assert md[2] == "| s | k=a | 1 | 0.900 |" and md[3] == "| s | k=b | ERROR | ERROR |"
    assert md[4:] == ["| **combined** | k=a | 1 | 0.900 |",
                      "| **mean of scenarios** | k=a | 1.000 | 0.900 |"]


@pytest.mark.parametrize("kind", ["sort", "bytetrack", "strongsort", "deepsort"])
def test_pipeline_builds_each_variant(kind: str) -> None:
    cfg = pipeline.default_config()
    cfg["detector"]["kind"] = "oracle"
    cfg["tracker"]["kind"] = kind
    cfg["tracker"]["ego_motion"] = True
    pipe = pipeline.PerceptionPipeline(cfg, 0)
    assert pipe.tracker is not None and pipe.ego_motion is not None
    assert (pipe.encoder_name == "none") == (kind in ("sort", "bytetrack"))


def test_pipeline_unknown_tracker_is_input_error() -> None:
    cfg = pipeline.default_config()
    cfg["detector"]["kind"] = "oracle"
    cfg["tracker"]["kind"] = "kalman"
    with pytest.raises(InputError, match="tracker.kind"):
        pipeline.PerceptionPipeline(cfg, 0)
