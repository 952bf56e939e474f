"""Scene conditions: presets resolve as declared, shadows fall where the projection puts
them, a low sun is warmer and darker, haze grows with range, glare sits at the sun's mirror
image, noise is seeded, and a scenario without conditions renders as before."""

from __future__ import annotations

import math

import numpy as np
import pytest

from paddysim.scenario.schema import CONDITIONS
from paddysim.sensors import condition_effects as fx
from paddysim.sensors import conditions as cond
from paddysim.sensors.camera import CameraConfig, depth_metres
from paddysim.world.world import World

STILL = {"transplanter": {"speed": 0.0, "start_pass": 8, "start_along": 8.0}}
FARMER = {"kind": "farmer", "start": [8.0, 0.0], "heading": 90, "height": 1.7, "hat": False}


# ------------------------------------------------------------------ resolving a block
def test_the_schema_names_every_preset():
    assert set(CONDITIONS["preset"].choices) == set(cond.PRESETS)
    assert cond.PRESETS["noon"] == {}


def test_keys_beside_a_preset_replace_its_values():
    c = cond.resolve({"preset": "low_sun", "light_intensity": 0.5,
                      "exposure": {"gamma": 1.2}}, [0.4, 0.3, 1.0], 0.0, seed=3)
    assert c.light_intensity == 0.5 and c.gamma == 1.2
    assert c.light_color == cond.PRESETS["low_sun"]["light_color"]
    assert c.contrast == cond.PRESETS["low_sun"]["exposure"]["contrast"]
    assert c.shadows and c.seed == 3


def test_no_block_is_no_conditions_and_an_empty_one_is_neutral():
    assert cond.resolve(None, [0.4, 0.3, 1.0], 0.0, 0) is None
    c = cond.resolve({}, [0.0, 0.0, 2.0], 0.0, 0)
    assert c.sun_direction == (0.0, 0.0, 1.0)  # the scenario's sun, normalised
    assert not c.lit and not c.toned and not c.shadows and c.glare == 0 == c.haze_density


def test_sun_angles_are_taken_from_the_machines_start_heading():
    # start heading north (yaw 90 deg); the sun 30 deg up on the machine's left: west
    c = cond.resolve({"sun_elevation_deg": 30.0, "sun_azimuth_deg": 90.0}, [1, 0, 0], math.pi / 2,
                     0)
    np.testing.assert_allclose(c.sun_direction, [-math.sqrt(3) / 2, 0.0, 0.5], atol=1e-12)
    # azimuth alone keeps the scenario's elevation (45 deg here)
    c = cond.resolve({"sun_azimuth_deg": 0.0}, [0.0, 1.0, 1.0], 0.0, 0)
    np.testing.assert_allclose(c.sun_direction, [math.sqrt(0.5), 0.0, math.sqrt(0.5)],
                               atol=1e-12)


# ------------------------------------------------------------------ pure image maths
def test_a_point_casts_its_shadow_along_the_sun():
    sun = np.array([0.0, 0.6, 0.8])
    out = fx.shadow_points(np.array([[1.0, 2.0, 3.0], [5.0, 5.0, -0.2]]), sun)
    np.testing.assert_allclose(out, [[1.0, 2.0 - 3.0 / 0.8 * 0.6, 0.0], [5.0, 5.0, 0.0]])


def _down_camera() -> tuple[np.ndarray, np.ndarray]:
    """A camera 10 m up looking straight down, image x = world x, image y = world -y:
    100 x 100 px, f = 100 px, centre (50, 50)."""
    pose = np.eye(4)
    pose[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
    pose[:3, 3] = [0.0, 0.0, 10.0]
    return np.array([[100.0, 0, 50], [0, 100.0, 50], [0, 0, 1]]), pose


def test_a_poles_shadow_fills_the_pixels_the_projection_gives():
    K, pose = _down_camera()
    # a 0.46 m square pole, 2 m tall, at the origin; the sun 45 deg up in the +x direction
    corners = np.array([[x, y, z] for x in (-0.23, 0.23) for y in (-0.23, 0.23) for z in (0, 2)])
    sun = np.array([1.0, 0.0, 1.0]) / math.sqrt(2)
    mask = fx.shadow_mask(corners, np.zeros(8, int), sun, K, pose, (100, 100))
    # on the ground x in [-2.23, 0.23], y in [-0.23, 0.23]: u = 50 + 10 x in [27.7, 52.3],
    # v = 50 - 10 y in [47.7, 52.3]: the pixel centres inside are columns 28..51, rows
    # 48..51; OpenCV's fill also takes the pixels its outline touches (half a pixel more)
    assert mask[48:52, 28:52].all()
    outside = np.ones_like(mask, bool)
    outside[47:53, 27:53] = False
    assert not mask[outside].any()


def test_a_shadow_reaching_behind_the_camera_is_clipped_not_wrapped():
    K, _ = _down_camera()
    pose = np.eye(4)  # 1 m up, looking level along world +x (camera x = world -y)
    pose[:3, :3] = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    pose[:3, 3] = [0.0, 0.0, 1.0]
    # a pole 3 m ahead; a sun ahead and low throws its shadow back past the camera
    corners = np.array([[x, y, z] for x in (2.9, 3.1) for y in (-0.1, 0.1) for z in (0, 2)])
    sun = np.array([1.0, 0.0, 0.2]) / math.hypot(1.0, 0.2)
    mask = fx.shadow_mask(corners, np.zeros(8, int), sun, K, pose, (100, 100))
    rows, cols = np.nonzero(mask)
    assert len(rows) and rows.min() > 50  # below the horizon only, from the pole down
    assert cols.min() >= 45 and cols.max() <= 54  # a narrow band, no wrapped triangle


def test_tone_and_saturation_by_hand():
    lut = fx.tone_lut(gain=2.0, contrast=1.0, gamma=1.0)
    assert lut[0] == 0 and lut[64] == 128 and lut[200] == 255
    lut = fx.tone_lut(gain=1.0, contrast=0.5, gamma=1.0)
    assert lut[0] == 64 and lut[255] == 191  # 0.25 and 0.75 of full scale
    grey = fx.saturation_matrix(0.0) @ np.array([255.0, 0.0, 0.0])
    np.testing.assert_allclose(grey, [0.299 * 255] * 3, rtol=1e-6)


def _effects(c: cond.Conditions, cfg: CameraConfig) -> fx.ConditionEffects:
    return fx.ConditionEffects(c, cfg.intrinsics(), cfg.width, cfg.height, depth_metres)


def _camera_pose(cfg: CameraConfig) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = cfg.mount_rotation()
    pose[:3, 3] = [0.0, 0.0, cfg.mount_height]
    return pose


def test_the_glare_peaks_at_the_suns_mirror_image():
    cfg = CameraConfig()  # pitch 12 deg down, fy 532.4 px
    c = cond.resolve({"glare": 1.0, "glare_spread_deg": 4.0, "sun_elevation_deg": 8.6,
                      "sun_azimuth_deg": 0.0}, [0, 0, 1], 0.0, 0)
    lobe = _effects(c, cfg).glare_lobe(_camera_pose(cfg))
    row, col = np.unravel_index(np.argmax(lobe), lobe.shape)
    fy = cfg.intrinsics()[1, 1]
    # the mirrored ray points 8.6 deg down, 3.4 deg above the optical axis
    expected_row = 240 - fy * math.tan(math.radians(12.0 - 8.6)) - 0.5
    assert abs(row - expected_row) <= 2 and abs(col - 319.5) <= 2
    assert lobe.max() > 0.95 and lobe[460, 20] < 1e-3
    # a glitter path: longer in rows than across
    tall = (lobe[:, col] > 0.5).sum()
    wide = (lobe[row, :] > 0.5).sum()
    assert tall > 2 * wide


def test_noise_is_seeded():
    cfg = CameraConfig(width=64, height=48)
    shape = (48, 64)
    rgb = np.full((*shape, 3), 100, np.uint8)
    seg = np.zeros(shape, np.int32)
    depth = np.ones(shape, np.float32)

    def frames(seed: int) -> list[bytes]:
        fx = _effects(cond.resolve({"exposure": {"noise": 5.0}}, [0, 0, 1], 0.0, seed), cfg)
        return [fx.finish(rgb, seg, depth, 99, _camera_pose(cfg)).tobytes() for _ in range(3)]

    a, b, c = frames(1), frames(1), frames(2)
    assert a == b and a != c and a[0] != a[1]
    noisy = np.frombuffer(a[0], np.uint8).astype(float)
    assert 4.0 < noisy.std() < 6.0 and abs(noisy.mean() - 100) < 0.5


# ------------------------------------------------------------------ rendered frames
def _render(make_scenario, extra: dict, name: str, steps: int = 0):
    with World(make_scenario({**STILL, "actors": [FARMER], **extra}, name)) as world:
        for _ in range(steps):
            world.step()
        return world.render(), world


def test_a_noon_preset_renders_the_bytes_of_no_conditions(make_scenario):
    plain, world = _render(make_scenario, {}, "plain")
    assert world.conditions is None and "conditions" not in world.scenario.data
    noon, _ = _render(make_scenario, {"conditions": {"preset": "noon"}}, "noon")
    assert plain.rgb.tobytes() == noon.rgb.tobytes()


def test_low_sun_is_warmer_and_darker(make_scenario):
    plain, _ = _render(make_scenario, {}, "plain")
    low, _ = _render(make_scenario, {"conditions": {"preset": "low_sun"}}, "low")
    a, b = plain.rgb.reshape(-1, 3).astype(float), low.rgb.reshape(-1, 3).astype(float)
    assert b.mean() < a.mean() - 15  # darker
    warm_a, warm_b = a[:, 0].mean() - a[:, 2].mean(), b[:, 0].mean() - b[:, 2].mean()
    assert warm_b > warm_a + 30  # red over blue
    top = low.rgb[low.seg[:, 320] < 0, 320]  # the sky column: warm at the horizon
    assert top[-1, 0] > top[-1, 2]


def _pixel(cfg: CameraConfig, ahead: float, left: float) -> tuple[float, float]:
    """The pixel of the water point [ahead, left] m from the machine's rear axle, by hand:
    the camera 1.72 m ahead of the axle, 1.3 m up, pitched down 12 deg (x right, y down,
    z forward)."""
    f, c = cfg.intrinsics()[0, 0], (cfg.width / 2, cfg.height / 2)
    p = math.radians(cfg.pitch_deg)
    fwd, h = ahead - 1.72, cfg.mount_height
    x, y, z = -left, -fwd * math.sin(p) + h * math.cos(p), fwd * math.cos(p) + h * math.sin(p)
    return f * x / z + c[0], f * y / z + c[1]


def test_shadows_darken_the_water_where_the_projection_puts_them(make_scenario):
    # the sun 45 deg up on the machine's right: a point h m up casts its shadow h m to the
    # left, onto the open water of the unplanted passes
    sun = {"sun_elevation_deg": 45.0, "sun_azimuth_deg": -90.0, "ambient": 0.5}
    lit, _ = _render(make_scenario, {"conditions": {**sun, "shadows": False}}, "lit")
    shaded, world = _render(make_scenario, {"conditions": {**sun, "shadows": True}}, "shaded")
    a, b = lit.rgb.astype(float).sum(axis=2), shaded.rgb.astype(float).sum(axis=2)
    cfg = world.camera_cfg
    u, v = _pixel(cfg, 8.0, 1.15)  # the torso's shadow (0.9..1.4 m up)
    win = (slice(int(v) - 2, int(v) + 3), slice(int(u) - 2, int(u) + 3))
    assert (shaded.seg[win] == world.field.water_uid).all()
    assert b[win].mean() < 0.75 * a[win].mean()
    u2, _ = _pixel(cfg, 8.0, -1.15)  # the same spot on the sunny side: untouched
    assert np.array_equal(a[win[0], int(u2) - 2:int(u2) + 3], b[win[0], int(u2) - 2:int(u2) + 3])
    rows, cols = np.nonzero(b < a - 10)
    assert len(cols) > 100 and cols.max() < _pixel(cfg, 8.0, -0.4)[0]  # only to the left
    assert (shaded.seg[rows, cols] >= 0).all()  # never the sky


def test_haze_moves_far_water_toward_its_colour_more_than_near(make_scenario):
    clear, world = _render(make_scenario, {}, "clear")
    haze = {"haze": {"color": [0.8, 0.8, 0.8], "density": 0.05}}
    hazy, _ = _render(make_scenario, {"conditions": haze}, "hazy")
    cfg = world.camera_cfg
    K = cfg.intrinsics()
    col = 100  # a column of open water on the left
    moved = {}
    for row in (150, 200, 300, 460):
        assert hazy.seg[row, col] == world.field.water_uid
        before, after = clear.rgb[row, col].astype(float), hazy.rgb[row, col].astype(float)
        share = (after - before) / (204.0 - before)
        # range to the water along this pixel's ray, by hand
        x, y = (col + 0.5 - K[0, 2]) / K[0, 0], (row + 0.5 - K[1, 2]) / K[1, 1]
        p = math.radians(cfg.pitch_deg)
        drop = y * math.cos(p) + math.sin(p)  # the ray (x, y, 1)'s fall per m of depth
        distance = cfg.mount_height / drop * math.sqrt(x * x + y * y + 1.0)
        expected = 1 - math.exp(-0.05 * distance)
        np.testing.assert_allclose(share, expected, atol=0.02)
        moved[row] = expected
    assert moved[150] > moved[200] > moved[300] > moved[460]


@pytest.mark.parametrize("preset", ["low_sun", "overcast", "haze"])
def test_presets_render_through_the_world(make_scenario, preset):
    frame, _ = _render(make_scenario, {"conditions": {"preset": preset}}, preset)
    assert frame.rgb.shape == (480, 640, 3) and frame.rgb.dtype == np.uint8


@pytest.mark.slow
def test_bench_sim_prices_every_preset():
    from paddysim.bench.sim import measure_conditions

    looks = measure_conditions(frames=2, warmup=1)
    assert list(looks) == ["none", *cond.PRESETS]
    for look in looks.values():
        assert look["render_fps"] > 0 and look["render_ms"] > 0
    assert looks["none"]["added_ms"] == 0.0
