"""Pitch and roll jitter of the camera: the crossbar shaking as the machine crosses
rough, rutted ground (``camera.jitter_pitch_deg``, ``camera.jitter_roll_deg``, RMS
degrees; 0 = a rigid mount, the default).

Each angle is a sum of three sines with frequencies drawn in 0.4–2.5 Hz and random
phases, scaled to the requested RMS: smooth, repeatable from the scenario's seed, and
known exactly to the simulator (a real machine reads it from its IMU).
"""

from __future__ import annotations

import math

import numpy as np


class CameraJitter:
    """``rotation(t)``: camera_from_jittered-camera ``(3, 3)`` at time ``t`` (s)."""

    def __init__(self, pitch_rms_deg: float, roll_rms_deg: float,
                 rng: np.random.Generator) -> None:
        self.terms = []
        for rms in (pitch_rms_deg, roll_rms_deg):
            freq = rng.uniform(0.4, 2.5, 3)
            phase = rng.uniform(0.0, 2 * math.pi, 3)
            amp = math.radians(rms) * math.sqrt(2.0 / 3.0)  # RMS of 3 unit sines: sqrt(3/2)
            self.terms.append((amp, freq, phase))
        self.active = pitch_rms_deg > 0 or roll_rms_deg > 0

    def angles(self, t: float) -> tuple[float, float]:
        """(pitch, roll) in radians at ``t``."""
        return tuple(float(a * np.sin(2 * math.pi * f * t + p).sum())
                     for a, f, p in self.terms)

    def rotation(self, t: float) -> np.ndarray:
        pitch, roll = self.angles(t)
        cp, sp, cr, sr = math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
        rx = np.array([[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]])  # about x (right)
        rz = np.array([[cr, -sr, 0.0], [sr, cr, 0.0], [0.0, 0.0, 1.0]])  # about z (forward)
        return rx @ rz
