"""PyBullet session set-up: a DIRECT client with the EGL renderer where it loads.

Rendering goes through the ``eglRenderer`` plugin (hardware OpenGL API; Mesa llvmpipe on
these machines). Where the plugin cannot load, the session falls back to TinyRenderer and
warns once.

Loading the plugin (an EGL display and context, the renderer's shaders) takes about 0.2 s,
paid by every new world: an env builds one per episode. With ``PADDYSIM_REUSE_EGL=1``
(:data:`REUSE_ENV`; the benchmark's worker processes set it) a closed EGL session is
kept, emptied with ``resetSimulation``, and the next world of the process takes it: frames
of a world built on it are byte-identical to those on a fresh one (tested), and the 110
episodes of the benchmark's v1 gave the rows of fresh sessions. It is off by default: in
the full test suite's sequence of worlds (one process, many kinds of use) a kept session
once drew dataset frames without their bodies, a case not yet understood. At most one
idle session is kept, and never one whose plugin draws its shadow-map pass (switched on
over an emptied session, that pass crashed the renderer).
"""

from __future__ import annotations

import contextlib
import importlib.util
import math
import os
import sys
import threading
import warnings
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from paddysim.world.egl_shadow import disable_shadow_pass


@contextlib.contextmanager
def quiet_native_stdout() -> Iterator[None]:
    """Silence what PyBullet's C code prints (build time, EGL driver banners),
    which would otherwise mix with the command's own output."""
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # no real stdout (some test runners): nothing to silence
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        _libc_fflush()  # C stdio buffers what it printed: flush it into /dev/null
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        os.close(saved[0])
        os.close(saved[1])
        os.close(devnull)


def _libc_fflush() -> None:
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):
        pass


with quiet_native_stdout():
    import pybullet as p

_warned_fallback = False
REUSE_ENV = "PADDYSIM_REUSE_EGL"  # "1": keep a closed EGL session for the next world
_IDLE: list[BulletSession] = []  # closed EGL sessions, emptied, for the next world
_IDLE_LOCK = threading.Lock()


def _reuse_wanted() -> bool:
    """Whether this process keeps closed EGL sessions for its next world (opt-in)."""
    return os.environ.get(REUSE_ENV, "0") == "1"


@dataclass
class BulletSession:
    """One physics client and the renderer chosen for it."""

    client: int
    renderer: int
    egl: bool
    shadow_pass: bool = False  # whether the EGL plugin still renders its shadow map
    closed: bool = False

    def close(self) -> None:
        """End this world's use of the client: an EGL one is emptied and kept for the next
        world (see the module docstring), any other disconnected. Closing twice is a no-op."""
        if self.closed:
            return
        self.closed = True
        with quiet_native_stdout(), contextlib.suppress(p.error):
            if self.egl and not self.shadow_pass and _reuse_wanted():
                p.resetSimulation(physicsClientId=self.client)
                with _IDLE_LOCK:
                    if not _IDLE:
                        _IDLE.append(BulletSession(self.client, self.renderer, self.egl,
                                                   self.shadow_pass))
                        return
            p.disconnect(self.client)


def release_idle() -> None:
    """Disconnect the kept EGL session, if any (the next world loads the plugin anew)."""
    with _IDLE_LOCK:
        idle = list(_IDLE)
        _IDLE.clear()
    for session in idle:
        with quiet_native_stdout(), contextlib.suppress(p.error):
            p.disconnect(session.client)


def egl_plugin_path() -> str | None:
    """The file of PyBullet's ``eglRenderer`` extension module, or None without one."""
    try:
        spec = importlib.util.find_spec("eglRenderer")
    except (ImportError, ValueError):
        return None
    return spec.origin if spec is not None and spec.origin else None


def connect(time_step: float, use_egl: bool = True) -> BulletSession:
    """A DIRECT client with a fixed time step (s) and, where possible, the EGL plugin (an
    idle emptied EGL session of this process when there is one)."""
    reused = None
    if use_egl and _reuse_wanted():
        with _IDLE_LOCK:
            reused = _IDLE.pop() if _IDLE else None
    if reused is not None and p.isConnected(physicsClientId=reused.client):
        p.setTimeStep(time_step, physicsClientId=reused.client)
        p.setGravity(0, 0, -9.81, physicsClientId=reused.client)
        return reused
    with quiet_native_stdout():
        client = p.connect(p.DIRECT)
        p.setTimeStep(time_step, physicsClientId=client)
        p.setGravity(0, 0, -9.81, physicsClientId=client)
        egl = False
        plugin_path = egl_plugin_path() if use_egl else None
        if plugin_path is not None:
            plugin = p.loadPlugin(plugin_path, "_eglRendererPlugin", physicsClientId=client)
            egl = plugin >= 0
    renderer = p.ER_BULLET_HARDWARE_OPENGL if egl else p.ER_TINY_RENDERER
    # the plugin's shadow map costs ~40 % of a frame and shows nothing here (egl_shadow.py)
    shadow_pass = egl and not disable_shadow_pass(plugin_path)
    return BulletSession(client=client, renderer=renderer, egl=egl, shadow_pass=shadow_pass)


def warn_tiny_renderer() -> None:
    """Say once per process that rendering fell back to TinyRenderer."""
    global _warned_fallback
    if not _warned_fallback:
        warnings.warn("paddysim: the EGL renderer plugin could not load; rendering falls back "
                      "to TinyRenderer (software, slower, no transparency)", stacklevel=3)
        _warned_fallback = True


def mirror_quaternion(quat: np.ndarray) -> np.ndarray:
    """Quaternion(s) (..., 4) xyzw of M R M, M = diag(1, 1, -1): a pose seen in the water.

    Reflecting a rotation through the plane z = 0 gives a proper rotation about the axis
    (-ax, -ay, az), i.e. quaternion (-x, -y, z, w).
    """
    out = np.array(quat, dtype=float, copy=True)
    out[..., 0] *= -1.0
    out[..., 1] *= -1.0
    return out


def matrix_to_quaternion(rot: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) to quaternions (..., 4) in PyBullet's xyzw order.

    Each matrix takes the numerically safe branch of the classic conversion (largest of
    the trace and the diagonal); all four are computed array-wide and one is picked."""
    rot = np.asarray(rot, dtype=float)
    m = rot.reshape(-1, 3, 3)
    r00, r01, r02 = m[:, 0, 0], m[:, 0, 1], m[:, 0, 2]
    r10, r11, r12 = m[:, 1, 0], m[:, 1, 1], m[:, 1, 2]
    r20, r21, r22 = m[:, 2, 0], m[:, 2, 1], m[:, 2, 2]
    tr = r00 + r11 + r22
    with np.errstate(invalid="ignore", divide="ignore"):  # unpicked branches may be NaN
        s0 = np.sqrt(tr + 1.0) * 2
        s1 = np.sqrt(1.0 + r00 - r11 - r22) * 2
        s2 = np.sqrt(1.0 + r11 - r00 - r22) * 2
        s3 = np.sqrt(1.0 + r22 - r00 - r11) * 2
        candidates = np.stack([
            np.stack([(r21 - r12) / s0, (r02 - r20) / s0, (r10 - r01) / s0, 0.25 * s0], -1),
            np.stack([0.25 * s1, (r01 + r10) / s1, (r02 + r20) / s1, (r21 - r12) / s1], -1),
            np.stack([(r01 + r10) / s2, 0.25 * s2, (r12 + r21) / s2, (r02 - r20) / s2], -1),
            np.stack([(r02 + r20) / s3, (r12 + r21) / s3, 0.25 * s3, (r10 - r01) / s3], -1),
        ])
    branch = np.where(tr > 0, 0, np.where((r00 > r11) & (r00 > r22), 1,
                                          np.where(r11 > r22, 2, 3)))
    quats = candidates[branch, np.arange(len(m))]
    return quats.reshape(rot.shape[:-2] + (4,))


def rot_z(yaw: float) -> np.ndarray:
    """3x3 rotation about z by ``yaw`` radians."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_y(pitch: float) -> np.ndarray:
    """3x3 rotation about y by ``pitch`` radians (positive tips +x towards -z)."""
    c, s = np.cos(pitch), np.sin(pitch)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_x(roll: float) -> np.ndarray:
    """3x3 rotation about x by ``roll`` radians."""
    c, s = np.cos(roll), np.sin(roll)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def align_z_to(direction: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) taking the local z axis onto ``direction`` (any length > 0).

    Rodrigues' formula for the shortest rotation, written out: with d the unit direction
    and c = d_z, R = I + [v]x + [v]x^2 / (1 + c) for v = z x d. Scalar maths: posing calls
    this about 70 times a frame.
    """
    x, y, z = (float(v) for v in direction)
    n = math.sqrt(x * x + y * y + z * z)
    x, y, c = x / n, y / n, z / n
    if x * x + y * y < 1e-18 or 1.0 + c < 1e-9:  # (anti)parallel: 1 / (1 + c) blows up
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = 1.0 / (1.0 + c)
    return np.array([[1.0 - x * x * k, -x * y * k, x],
                     [-x * y * k, 1.0 - y * y * k, y],
                     [-x, -y, c]])
