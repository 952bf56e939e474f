"""The stages of ``bench/gpu.sh``: probe, closed loop, data, training, evaluation, summary.

``python bench/gpu_job.py --out DIR [--dry-run]`` runs each stage in a subprocess of its
own with a time budget (``--stage NAME`` runs one), so that a stage that fails or runs
out of time leaves the others' results; every stage writes ``WORK/NAME.json``. At the
end ``DIR`` holds at most 8 files: ``probe.json``, ``summary.json``, ``evaluate.json``,
the trained weights (``yolov3-paddy.pt``, or int8 parts when too large to come back; see
pack_weights.py) and the log that gpu.sh writes beside them.

Parameters come from the environment (seconds, counts; the dry run's in brackets):

======================  ==========================================================
``GPU_DEVICE``          detector and training device: ``cuda`` (dry run: ``cpu``)
``TOTAL_BUDGET``        the whole job, s: 500 [85]
``PROBE_BUDGET``        45 [20]
``LOOP_BUDGET``         closed loop, all modes: 110 [30]; ``LOOP_FRAMES`` 150 [4]
``LOOP_MODES``          ``inline,overlapped,overlapped-cpu`` (the last: the CPU
                        detector on the same machine, the baseline)
``DATASET_BUDGET``      100 [30]; ``TRAIN_IMAGES`` 4000 [6] (cut to what the measured
                        rate fits), ``HELDOUT_IMAGES`` 200 [4], ``DATA_WORKERS`` 16 [1]
``TRAIN_BUDGET``        s of stepping: 150 [-]; ``TRAIN_STEPS`` (a step count instead)
                        [2]; ``TRAIN_CONFIG`` yolov3-paddy [yolov3-paddy-lite];
                        ``TRAIN_IMG_SIZE`` 512x384
                        [128x96]; ``TRAIN_BATCH`` 32 [2]; ``TRAIN_WORKERS`` 12 [0]
``EVAL_BUDGET``         60 [40]; ``EVAL_THREADS`` 16 [2]
``PACK_PART_MIB``       largest returned weights file: 15 [1, so that the small
                        model of the dry run takes the int8 path of the large one]
======================  ==========================================================

The dry run trains ``yolov3-paddy-lite`` (the full width costs a 170 MB file on two
cores) and times the loop inline and overlapped only.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
MAX_FILES = 8
STAGES = ("probe", "loop", "dataset", "train", "evaluate")

FULL = {"GPU_DEVICE": "cuda", "TOTAL_BUDGET": 500, "PROBE_BUDGET": 45, "LOOP_BUDGET": 110,
        "LOOP_FRAMES": 150, "LOOP_MODES": "inline,overlapped,overlapped-cpu",
        "DATASET_BUDGET": 100, "TRAIN_IMAGES": 4000, "HELDOUT_IMAGES": 200,
        "DATA_WORKERS": 16, "TRAIN_BUDGET": 150, "TRAIN_STEPS": 0,
        "TRAIN_CONFIG": "yolov3-paddy", "TRAIN_IMG_SIZE": "512x384", "TRAIN_BATCH": 32,
        "TRAIN_WORKERS": 12, "EVAL_BUDGET": 60, "EVAL_THREADS": 16, "PACK_PART_MIB": 15}
DRY = {**FULL, "GPU_DEVICE": "cpu", "TOTAL_BUDGET": 85, "PROBE_BUDGET": 20, "LOOP_BUDGET": 30,
       "LOOP_FRAMES": 4, "DATASET_BUDGET": 30, "TRAIN_IMAGES": 6, "HELDOUT_IMAGES": 4,
       "DATA_WORKERS": 1, "TRAIN_BUDGET": 30, "TRAIN_STEPS": 2, "TRAIN_IMG_SIZE": "128x96",
       "LOOP_MODES": "inline,overlapped", "TRAIN_CONFIG": "yolov3-paddy-lite",
       "TRAIN_BATCH": 2, "TRAIN_WORKERS": 0, "EVAL_BUDGET": 40, "EVAL_THREADS": 2,
       "PACK_PART_MIB": 1}
#: the seed of the held-out set: the one the detector cards hold out
HELDOUT_SEED = 5001
TRAIN_SEED = 11


def params(dry: bool) -> dict:
    """The job's parameters: the defaults of the mode, overridden by the environment."""
    base = DRY if dry else FULL
    out = {}
    for key, default in base.items():
        raw = os.environ.get(key)
        out[key] = default if raw in (None, "") else type(default)(raw)
    out["DRY_RUN"] = dry
    return out


def log(msg: str) -> None:
    print(f"[gpu_job {time.strftime('%H:%M:%S')}] {msg}", flush=True)


def write_json(path: Path, data: dict) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=str) + "\n")
    tmp.replace(path)


def read_json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def work_dir(dry: bool) -> Path:
    """Where the stages keep data and weights (``GPU_WORK``; default under the temp dir)."""
    root = Path(os.environ.get("GPU_WORK") or Path(tempfile.gettempdir()) / "paddysim-gpu")
    return root / ("dry" if dry else "run")


def _python(*args: str) -> list[str]:
    return [sys.executable, *args]


def run_group(cmd: list[str], timeout: float, env: dict | None = None,
              capture: bool = False) -> subprocess.CompletedProcess:
    """``subprocess.run`` in a process group of its own, the whole group killed when it
    runs past ``timeout`` s (DataLoader and dataset workers included), which then raises
    :class:`subprocess.TimeoutExpired` as ``subprocess.run`` does."""
    pipe = subprocess.PIPE if capture else None
    with subprocess.Popen(cmd, env=env, stdout=pipe, stderr=pipe, text=True,
                          start_new_session=True) as proc:
        try:
            out, err = proc.communicate(timeout=max(1.0, timeout))
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            raise
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


# ---------------------------------------------------------------- probe

def stage_probe(p: dict, work: Path) -> dict:
    """The machine and its EGL (:mod:`gpu_probe`); the environment the later stages need
    goes to ``work/env.json``."""
    sys.path.insert(0, str(HERE))
    from gpu_probe import probe_egl, probe_host

    info = probe_host(p["DRY_RUN"])
    egl, extra = probe_egl(max(10.0, p["PROBE_BUDGET"] - 10), work_dir(False).parent)
    info["egl"] = egl
    info["env_for_later_stages"] = extra
    write_json(work / "env.json", extra)
    return info


# ---------------------------------------------------------------- closed loop

def _loop_modes(text: str, device: str) -> list[tuple[str, bool, str]]:
    modes = []
    for name in [m.strip() for m in text.split(",") if m.strip()]:
        overlap = name.startswith("overlapped")
        dev = "cpu" if name.endswith("-cpu") else device
        modes.append((name, overlap, dev))
    return modes


def run_loop(out: Path, frames: int, modes: list[tuple[str, bool, str]],
             weights: str | None, detector: str) -> dict:
    """``paddysim bench loop``'s code path (crossing_farmer, 640×480, video) per mode,
    with ``detector.device`` set; each mode's ``report.json`` timing as it finishes."""
    from paddysim.bench.common import machine
    from paddysim.commands.run import make_perception
    from paddysim.loop import pipeline, runner
    from paddysim.scenario import load_scenario
    from perception.build import set_dotted

    scenario = load_scenario("crossing_farmer")
    result: dict = {"benchmark": "loop", "scenario": scenario.name, "frames": frames,
                    "size": "640x480", "detector": detector,
                    "weights": weights or "shipped", "modes": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for name, overlap, device in modes:
            t0 = time.perf_counter()
            try:
                config = pipeline.default_config()
                if weights:
                    config["detector"]["weights"] = weights
                set_dotted(config, "detector.device", device)
                report = runner.run(scenario, Path(tmp) / name,
                                    runner.RunOptions(frames=frames, video=True, progress=False),
                                    make_perception(config, scenario.seed, overlap))
                result["modes"][name] = {"device": device, "overlapped": overlap,
                                         "wall_s": round(time.perf_counter() - t0, 2),
                                         **report["timing"]}
            except Exception as err:  # noqa: BLE001 - one mode's failure is reported, the rest run
                result["modes"][name] = {"device": device, "error": f"{type(err).__name__}: {err}",
                                         "traceback": traceback.format_exc().splitlines()[-4:]}
            write_json(out, result)
    result["machine"] = machine()
    write_json(out, result)
    return result


def stage_loop(p: dict, work: Path) -> dict:
    return run_loop(work / "loop.partial.json", p["LOOP_FRAMES"],
                    _loop_modes(p["LOOP_MODES"], p["GPU_DEVICE"]), None, "yolov3-paddy-lite")


# ---------------------------------------------------------------- data

def _dataset(out: Path, images: int, seed: int, workers: int, timeout: float) -> dict:
    cmd = _python("-m", "paddysim.cli", "dataset", "--images", str(images), "--out", str(out),
                  "--seed", str(seed), "--workers", str(workers), "--format", "yolo", "--quiet")
    t0 = time.perf_counter()
    res = run_group(cmd, max(5.0, timeout), capture=True)
    seconds = time.perf_counter() - t0
    if res.returncode != 0:
        raise RuntimeError(f"paddysim dataset exit {res.returncode}: {res.stderr.strip()[-800:]}")
    n = len(list((out / "images").glob("*"))) if (out / "images").is_dir() else 0
    return {"path": str(out), "images": n, "seed": seed, "workers": workers,
            "seconds": round(seconds, 2), "images_per_s": round(n / max(seconds, 1e-9), 2)}


def stage_dataset(p: dict, work: Path) -> dict:
    """The held-out set first (its rate sizes the training set to the budget left)."""
    t0 = time.perf_counter()
    budget = p["DATASET_BUDGET"]
    held = _dataset(work / "heldout", p["HELDOUT_IMAGES"], HELDOUT_SEED, p["DATA_WORKERS"],
                    budget * 0.45)
    left = budget - (time.perf_counter() - t0) - 5
    # the rate includes one start-up, which the second run pays again: keep 30 % in hand
    fit = int(held["images_per_s"] * left * 0.7)
    wanted = p["TRAIN_IMAGES"]
    images = max(1, min(wanted, fit)) if not p["DRY_RUN"] else wanted
    train = _dataset(work / "train", images, TRAIN_SEED, p["DATA_WORKERS"], left)
    return {"heldout": held, "train": {**train, "asked": wanted}}


# ---------------------------------------------------------------- training

def stage_train(p: dict, work: Path) -> dict:
    sys.path.insert(0, str(HERE))
    from gpu_train import train_budget

    threads = None if p["GPU_DEVICE"] == "cuda" else 2
    return train_budget(work / "train", work / "trained", config=p["TRAIN_CONFIG"],
                        img_size=p["TRAIN_IMG_SIZE"], batch_size=p["TRAIN_BATCH"],
                        seconds=p["TRAIN_BUDGET"], max_steps=p["TRAIN_STEPS"] or None,
                        device=p["GPU_DEVICE"], workers=p["TRAIN_WORKERS"], threads=threads)


# ---------------------------------------------------------------- evaluation

def stage_evaluate(p: dict, work: Path) -> dict:
    """``perception evaluate`` on the held-out set: the trained weights, the int8 copy
    that comes back when they are too large (its cost measured here), and the shipped lite
    model for reference."""
    sys.path.insert(0, str(HERE))
    from pack_weights import pack, unpack

    trained = work / "trained" / "weights.pt"
    packed = pack(trained, work / "packed", p["TRAIN_CONFIG"], p["PACK_PART_MIB"] * 2**20)
    weights = [str(trained)]
    if packed["int8"]:
        back = unpack([work / "packed" / f for f in packed["files"]], work / "packed" / "int8.pt")
        weights.append(str(back))
    shipped = ROOT / "assets" / "models" / "yolov3-paddy-lite.pt"
    if shipped.is_file():
        weights.append(str(shipped))
    out = work / "evaluate.json"
    cmd = _python("-m", "perception.cli", "evaluate", "--data", str(work / "heldout"),
                  "--threads", str(p["EVAL_THREADS"]), "--json", str(out))
    for w in weights:
        cmd += ["--weights", w]
    res = run_group(cmd, float(os.environ.get("STAGE_LEFT_S", "3600")), capture=True)
    if res.returncode != 0:
        raise RuntimeError(f"perception evaluate exit {res.returncode}: {res.stderr.strip()[-800:]}")
    return {"packed": packed, "weights": weights, "evaluate": read_json(out)}


# ---------------------------------------------------------------- orchestration

def run_stage(name: str, p: dict, work: Path) -> int:
    """In this process: one stage, its result (or its error) into ``WORK/NAME.json``."""
    fn = {"probe": stage_probe, "loop": stage_loop, "dataset": stage_dataset,
          "train": stage_train, "evaluate": stage_evaluate}[name]
    t0 = time.perf_counter()
    try:
        result = {"status": "ok", **fn(p, work)}
        rc = 0
    except Exception as err:  # noqa: BLE001 - written down, the job goes on
        result = {"status": "error", "error": f"{type(err).__name__}: {err}",
                  "traceback": traceback.format_exc().splitlines()[-6:]}
        rc = 1
    result["seconds"] = round(time.perf_counter() - t0, 2)
    write_json(work / f"{name}.json", result)
    return rc


def _stage_budget(name: str, p: dict) -> float:
    if name == "train":
        return p["TRAIN_BUDGET"] + (45 if not p["DRY_RUN"] else 0)
    return float(p[{"evaluate": "EVAL_BUDGET"}.get(name, f"{name.upper()}_BUDGET")])


def orchestrate(out: Path, dry: bool) -> int:
    p = params(dry)
    out.mkdir(parents=True, exist_ok=True)
    work = work_dir(dry)
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    deadline = time.perf_counter() + p["TOTAL_BUDGET"]
    env = dict(os.environ)
    stages: dict[str, dict] = {}
    log(f"parameters: {json.dumps(p)}")
    for name in STAGES:
        left = deadline - time.perf_counter() - 5
        needs = {"train": ("dataset",), "evaluate": ("train", "dataset")}.get(name, ())
        if any(stages.get(n, {}).get("status") != "ok" for n in needs):
            stages[name] = {"status": "skipped", "reason": f"needs {', '.join(needs)}"}
            log(f"{name}: skipped ({stages[name]['reason']})")
            continue
        if left < 5:
            stages[name] = {"status": "skipped", "reason": "the total budget is spent"}
            log(f"{name}: skipped (no time left)")
            continue
        timeout = min(_stage_budget(name, p), left)
        log(f"{name}: start (budget {timeout:.0f} s)")
        t0 = time.perf_counter()
        try:
            run_group(_python(str(Path(__file__).resolve()), "--stage", name,
                              "--work", str(work), *(["--dry-run"] if dry else [])),
                      timeout, env={**env, "STAGE_LEFT_S": str(int(timeout))})
            res = read_json(work / f"{name}.json") or {"status": "error",
                                                        "error": "the stage wrote no result"}
        except subprocess.TimeoutExpired:
            res = {"status": "timeout", "error": f"ran past its {timeout:.0f} s"}
            partial = read_json(work / f"{name}.partial.json")
            if partial:
                res["partial"] = partial
        except OSError as err:  # the interpreter could not start: recorded, the job goes on
            res = {"status": "error", "error": f"{type(err).__name__}: {err}"}
        res["wall_s"] = round(time.perf_counter() - t0, 2)
        stages[name] = res
        log(f"{name}: {res['status']} in {res['wall_s']} s"
            + (f" ({res.get('error')})" if res["status"] != "ok" else ""))
        if name == "probe":
            env.update(read_json(work / "env.json") or {})
            write_json(out / "probe.json", res)
    return finish(out, work, p, stages)


def _figures(evaluation: dict | None) -> list[dict]:
    rows = []
    for r in (evaluation or {}).get("results", []) if isinstance(evaluation, dict) else []:
        rows.append({k: r.get(k) for k in ("weights", "config", "AP50", "mIoU", "mIoU_matched",
                                            "precision", "recall", "images") if k in r})
    return rows


def finish(out: Path, work: Path, p: dict, stages: dict[str, dict]) -> int:
    """``summary.json`` and the files to bring back, at most :data:`MAX_FILES`."""
    probe = stages.get("probe", {})
    evaluation = stages.get("evaluate", {})
    summary = {
        "dry_run": p["DRY_RUN"], "parameters": p,
        "card": {"cuda": probe.get("cuda"), "nvidia_smi": probe.get("nvidia_smi"),
                 "egl": {k: probe.get("egl", {}).get(k) for k in
                         ("mode", "gl_vendor", "gl_renderer", "ms_per_frame_640x480", "fallback")},
                 "cpus": probe.get("cpus"), "torch": probe.get("torch"),
                 "python": probe.get("python")},
        "stages": {n: {"status": s.get("status"), "wall_s": s.get("wall_s"),
                       **({"error": s["error"]} if s.get("error") else {})}
                   for n, s in stages.items()},
        "loop": stages.get("loop") if stages.get("loop", {}).get("status") == "ok"
        else stages.get("loop", {}).get("partial"),
        "dataset": {k: v for k, v in stages.get("dataset", {}).items() if k in ("heldout", "train")},
        "train": {k: v for k, v in stages.get("train", {}).items() if k != "status"},
        "evaluate": _figures(evaluation.get("evaluate")),
        "weights_back": evaluation.get("packed"),
    }
    files = ["probe.json", "summary.json", "log.txt"]
    packed = evaluation.get("packed") or {}
    for name in packed.get("files", []):
        shutil.copy(work / "packed" / name, out / name)
        files.append(name)
    if evaluation.get("evaluate") and len(files) < MAX_FILES:
        write_json(out / "evaluate.json", evaluation["evaluate"])
        files.append("evaluate.json")
    summary["files"] = files
    write_json(out / "summary.json", summary)
    if not (out / "probe.json").exists():
        write_json(out / "probe.json", probe or {"status": "missing"})
    ok = all(s.get("status") == "ok" for s in stages.values())
    states = ", ".join(f"{n} {s.get('status')}" for n, s in stages.items())
    log(f"done: {states}; files: {', '.join(files)}")
    return 0 if ok else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "gpu-out")
    ap.add_argument("--dry-run", action="store_true")
    ap.add_argument("--stage", choices=STAGES)
    ap.add_argument("--work", type=Path)
    args = ap.parse_args(argv)
    dry = args.dry_run or os.environ.get("DRY_RUN", "") not in ("", "0")
    if args.stage:
        return run_stage(args.stage, params(dry), args.work)
    return orchestrate(args.out, dry)


if __name__ == "__main__":
    sys.exit(main())
