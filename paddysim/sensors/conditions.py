"""Scene conditions as a scenario declares them: light colour and intensity, sky colour,
shadows, the sun's glare, haze, camera exposure.

:func:`resolve` turns a scenario's ``conditions`` block (a preset from :data:`PRESETS`,
keys given beside ``preset`` replacing the preset's) and its sun into one frozen
:class:`Conditions`; :mod:`paddysim.sensors.condition_effects` applies them to the
rendered frames. A scenario without a ``conditions`` block builds none of this: its
frames are the bytes they were.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

RGB = tuple[float, float, float]


@dataclass(frozen=True)
class Conditions:
    """One scene's conditions, resolved from a preset and the scenario's keys.

    Colours are RGB in 0..1 (factors on, or levels of, the 8-bit image). ``sun_direction`` is a unit vector (3,) in the world
    frame pointing toward the sun (PyBullet's ``lightDirection``). ``light_intensity``,
    ``gain``: factors (1 = as rendered); ``ambient``: the share of the light (0..1) left
    in a shadow; ``glare``: the peak brightness the sun's reflection adds (share of full
    scale), ``glare_spread_deg``: its lobe's radius in elevation (deg, 1/e; narrower
    across, see :meth:`~paddysim.sensors.condition_effects.ConditionEffects.glare_lobe`);
    ``haze_density``: extinction (1/m), a pixel at range r keeps ``exp(-density r)`` of
    its colour;
    ``contrast`` about mid-grey, ``gamma`` (out = in ** gamma: above 1 darkens the
    mid-tones), ``saturation`` (0 = grey), ``noise``: sensor noise sigma (8-bit levels).
    ``sky_zenith`` / ``sky_horizon`` None keep the camera's sky."""

    sun_direction: tuple[float, float, float]
    light_color: RGB = (1.0, 1.0, 1.0)
    light_intensity: float = 1.0
    sky_zenith: RGB | None = None
    sky_horizon: RGB | None = None
    shadows: bool = False
    ambient: float = 0.5
    glare: float = 0.0
    glare_spread_deg: float = 6.0
    haze_color: RGB = (0.8, 0.8, 0.8)
    haze_density: float = 0.0
    gain: float = 1.0
    contrast: float = 1.0
    gamma: float = 1.0
    saturation: float = 1.0
    noise: float = 0.0
    seed: int = 0

    @property
    def lit(self) -> bool:
        """Whether the light's colour or intensity changes the render."""
        return self.light_intensity != 1.0 or self.light_color != (1.0, 1.0, 1.0)

    @property
    def toned(self) -> bool:
        """Whether gain, contrast or gamma change the image."""
        return (self.gain, self.contrast, self.gamma) != (1.0, 1.0, 1.0)


#: the named looks. ``noon`` is the renderer as it is (the reference); the others give
#: what the conditions they name do outdoors: a low sun is warm, casts long
#: shadows and glints on the water ahead, its sky deep blue above and warm at the horizon;
#: overcast light is dim, grey and flat (no shadows, no glare, muted colours, a little
#: more sensor noise at the higher gain it needs); haze whitens the far field.
PRESETS: dict[str, dict[str, Any]] = {
    "noon": {},
    "low_sun": {
        "sun_elevation_deg": 8.6, "sun_azimuth_deg": 25.0,  # ahead-left of the start
        "light_color": (1.0, 0.8, 0.58), "light_intensity": 0.82,
        "sky_zenith": (0.33, 0.47, 0.74), "sky_horizon": (0.96, 0.76, 0.55),
        "shadows": True, "ambient": 0.45, "glare": 0.9, "glare_spread_deg": 5.0,
        "exposure": {"contrast": 1.1, "saturation": 1.1}},
    "overcast": {
        "light_color": (0.93, 0.95, 1.0), "light_intensity": 0.72,
        "sky_zenith": (0.6, 0.62, 0.65), "sky_horizon": (0.78, 0.79, 0.8),
        "haze": {"color": (0.72, 0.73, 0.75), "density": 0.004},
        "exposure": {"contrast": 0.85, "saturation": 0.7, "noise": 2.0}},
    "haze": {
        "light_color": (1.0, 0.97, 0.92), "light_intensity": 0.92,
        "sky_zenith": (0.68, 0.72, 0.77), "sky_horizon": (0.86, 0.86, 0.84),
        "glare": 0.2, "glare_spread_deg": 12.0,
        "haze": {"color": (0.8, 0.8, 0.78), "density": 0.03},
        "exposure": {"contrast": 0.9, "saturation": 0.85}},
}
_TOP = ("light_color", "light_intensity", "sky_zenith", "sky_horizon", "shadows", "ambient",
        "glare", "glare_spread_deg")
_EXPOSURE = ("gain", "contrast", "gamma", "saturation", "noise")


def _flatten(block: dict[str, Any]) -> dict[str, Any]:
    """A conditions mapping (preset or scenario) → Conditions keywords; None = not given."""
    out = {k: block[k] for k in (*_TOP, "sun_elevation_deg", "sun_azimuth_deg")
           if block.get(k) is not None}
    haze = block.get("haze") or {}
    for key, name in (("color", "haze_color"), ("density", "haze_density")):
        if haze.get(key) is not None:
            out[name] = haze[key]
    exposure = block.get("exposure") or {}
    out.update({k: exposure[k] for k in _EXPOSURE if exposure.get(k) is not None})
    return out


def sun_vector(elevation_deg: float, azimuth_deg: float, start_yaw: float
               ) -> tuple[float, float, float]:
    """Unit vector toward the sun (world frame) at ``elevation_deg`` above the horizon
    and ``azimuth_deg`` from the machine's start heading ``start_yaw`` (rad), + = left."""
    el, az = math.radians(elevation_deg), start_yaw + math.radians(azimuth_deg)
    return (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))


def sun_angles(direction: Sequence[float], start_yaw: float) -> tuple[float, float]:
    """(elevation, azimuth from the start heading) in degrees of a world vector (3,)
    toward the sun: the inverse of :func:`sun_vector`."""
    x, y, z = (float(c) for c in direction)
    elevation = math.degrees(math.atan2(z, math.hypot(x, y)))
    azimuth = math.degrees(math.atan2(y, x) - start_yaw)
    return elevation, (azimuth + 180.0) % 360.0 - 180.0


def resolve(block: dict[str, Any] | None, sun_direction: Sequence[float], start_yaw: float,
            seed: int) -> Conditions | None:
    """The validated ``conditions`` mapping of a scenario → :class:`Conditions`, or None
    without one. Keys given replace the preset's; ``sun_elevation_deg`` (with
    ``sun_azimuth_deg``) replace the elevation / azimuth of the scenario's
    ``sun.direction``; the one not given keeps its value."""
    if block is None:
        return None
    keys = _flatten(PRESETS[block.get("preset") or "noon"])
    keys.update(_flatten(block))
    elevation = keys.pop("sun_elevation_deg", None)
    azimuth = keys.pop("sun_azimuth_deg", None)
    v = np.asarray(sun_direction, float)
    sun = tuple((v / max(float(np.linalg.norm(v)), 1e-9)).tolist())
    if elevation is not None or azimuth is not None:
        el0, az0 = sun_angles(sun, start_yaw)
        sun = sun_vector(el0 if elevation is None else elevation,
                         az0 if azimuth is None else azimuth, start_yaw)
    for k in ("light_color", "sky_zenith", "sky_horizon", "haze_color"):
        if k in keys:
            keys[k] = tuple(float(c) for c in keys[k])
    return Conditions(sun_direction=sun, seed=int(seed), **keys)  # type: ignore[arg-type]
