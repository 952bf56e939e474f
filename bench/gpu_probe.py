"""The GPU job's first stage: what the lent machine is (Python, torch, CUDA, nvidia-smi,
packages) and whether PyBullet's EGL plugin renders there on the GPU, in software or not at
all (then the later stages fall back to TinyRenderer). See :mod:`gpu_job`."""

from __future__ import annotations

import json
import os
import platform
import re
import subprocess
import sys
import time
from pathlib import Path

EGL_SCRIPT = r"""
import importlib.util, json, time
import pybullet as p
c = p.connect(p.DIRECT)
spec = importlib.util.find_spec("eglRenderer")
plugin = p.loadPlugin(spec.origin, "_eglRendererPlugin") if spec and spec.origin else -1
renderer = p.ER_BULLET_HARDWARE_OPENGL if plugin >= 0 else p.ER_TINY_RENDERER
box = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.5, 0.5, 0.5], rgbaColor=[0.8, 0.3, 0.2, 1])
ground = p.createVisualShape(p.GEOM_BOX, halfExtents=[20, 20, 0.01], rgbaColor=[0.3, 0.5, 0.3, 1])
p.createMultiBody(0, -1, ground, [0, 0, -0.01])
for i in range(20):
    p.createMultiBody(0, -1, box, [i % 5 - 2.0, i // 5 + 2.0, 0.5])
view = p.computeViewMatrix([0, -4, 2], [0, 3, 0], [0, 0, 1])
proj = p.computeProjectionMatrixFOV(60, 640 / 480, 0.1, 100)
times = []
for i in range(13):
    t0 = time.perf_counter()
    w, h, rgb, depth, seg = p.getCameraImage(640, 480, view, proj, renderer=renderer,
        flags=p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX)
    times.append((time.perf_counter() - t0) * 1000)
import numpy as np
rgb = np.asarray(rgb)
print("PROBE_JSON " + json.dumps({"plugin": plugin, "numpy": bool(p.isNumpyEnabled()),
    "ms_per_frame_640x480": round(sorted(times[3:])[len(times[3:]) // 2], 2),
    "mean_rgb": round(float(rgb[..., :3].mean()), 2)}), flush=True)
"""


def _egl_once(env: dict, timeout: float) -> dict:
    try:
        res = subprocess.run([sys.executable, "-c", EGL_SCRIPT], capture_output=True, text=True,
                             timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return {"mode": "failed", "error": f"timed out after {timeout:.0f} s"}
    text = res.stdout + res.stderr
    found = {k.lower(): v.strip() for k, v in re.findall(r"^(GL_VENDOR|GL_RENDERER|GL_VERSION)=(.*)$",
                                                       text, re.M)}
    choice = re.search(r"EGL device choice: (-?\d+) of (\d+)", text)
    if choice:
        found["egl_device_choice"], found["egl_devices"] = int(choice[1]), int(choice[2])
    line = next((ln for ln in text.splitlines() if ln.startswith("PROBE_JSON ")), None)
    if res.returncode != 0 or line is None:
        return {"mode": "failed", "returncode": res.returncode, **found,
                "error": text.strip().splitlines()[-3:]}
    found.update(json.loads(line[len("PROBE_JSON "):]))
    renderer = found.get("gl_renderer", "").lower()
    if found["plugin"] < 0:
        found["mode"] = "tiny"  # the plugin did not load: PyBullet's TinyRenderer (software)
    elif any(s in renderer for s in ("llvmpipe", "softpipe", "swrast", "software")):
        found["mode"] = "software"
    else:
        found["mode"] = "gpu"
    return found


NVIDIA_EGL_VENDOR = "/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json"


def probe_egl(budget: float, stub_root: Path) -> tuple[dict, dict]:
    """(the EGL report, environment additions for the later stages). Tries as found, then
    with the NVIDIA EGL vendor file named (the device README's advice when no driver is
    found); where the plugin crashes or hangs, later stages render with TinyRenderer."""
    env = dict(os.environ)
    first = _egl_once(env, budget / 2)
    tries = [first]
    extra: dict[str, str] = {}
    if first["mode"] != "gpu" and Path(NVIDIA_EGL_VENDOR).is_file() \
            and "__EGL_VENDOR_LIBRARY_FILENAMES" not in env:
        named = {"__EGL_VENDOR_LIBRARY_FILENAMES": NVIDIA_EGL_VENDOR}
        second = _egl_once({**env, **named}, budget / 2)
        tries.append(second)
        if second["mode"] == "gpu" or first["mode"] == "failed" and second["mode"] != "failed":
            extra.update(named)
    best = tries[-1] if extra else tries[0]
    report = {**best, "tries": len(tries)}
    if best["mode"] == "failed":
        # a stub module of that name makes paddysim's connect() fall back to TinyRenderer
        stub = stub_root / "no-egl"
        stub.mkdir(parents=True, exist_ok=True)
        (stub / "eglRenderer.py").write_text("# stands in for the EGL plugin, which failed\n")
        extra["PYTHONPATH"] = f"{stub}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"
        report["fallback"] = "TinyRenderer (the EGL plugin failed; see error)"
    return report, extra


def probe_host(dry_run: bool) -> dict:
    """The machine: Python, torch and CUDA (with a bf16 matmul rate), nvidia-smi, the
    packages the stages import."""
    info: dict = {"python": platform.python_version(), "executable": sys.executable,
                  "platform": platform.platform(), "cpus": os.cpu_count(),
                  "dry_run": dry_run}
    t0 = time.perf_counter()
    import torch

    info["torch"] = torch.__version__
    info["torch_import_s"] = round(time.perf_counter() - t0, 2)
    cuda: dict = {"available": torch.cuda.is_available(), "built_for": torch.version.cuda}
    if cuda["available"]:
        props = torch.cuda.get_device_properties(0)
        cuda.update(name=props.name, memory_gib=round(props.total_memory / 2**30, 1),
                    capability=f"{props.major}.{props.minor}",
                    multiprocessors=props.multi_processor_count,
                    cudnn=torch.backends.cudnn.version())
        a = torch.randn(4096, 4096, device="cuda", dtype=torch.bfloat16)
        for _ in range(3):
            a @ a
        torch.cuda.synchronize()
        t0 = time.perf_counter()
        for _ in range(20):
            a @ a
        torch.cuda.synchronize()
        cuda["bf16_matmul_tflops_4096"] = round(20 * 2 * 4096**3 / (time.perf_counter() - t0) / 1e12, 1)
    info["cuda"] = cuda
    try:
        smi = subprocess.run(["nvidia-smi", "--query-gpu=name,driver_version,memory.total",
                              "--format=csv,noheader"], capture_output=True, text=True, timeout=20)
        info["nvidia_smi"] = smi.stdout.strip() or smi.stderr.strip()
    except (OSError, subprocess.TimeoutExpired) as err:
        info["nvidia_smi"] = f"unavailable: {err}"
    versions = {}
    for name in ("numpy", "cv2", "gymnasium", "onnxruntime", "scipy", "yaml"):
        try:
            versions[name] = getattr(__import__(name), "__version__", "?")
        except ImportError:
            versions[name] = None
    info["packages"] = versions
    return info
