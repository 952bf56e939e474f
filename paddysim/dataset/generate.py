"""Plan a dataset into episodes, skip the finished ones, render the rest over worker
processes with a progress bar, then write the dataset-wide files.

Resuming: ``meta/settings.json`` (written first) pins the settings of a folder; a run
into the same folder with the same settings renders only the episodes without a record
and rewrites ``coco.json`` / ``dataset.yaml`` from all records. Episode ``i`` always
holds images ``i * F`` .. ``i * F + F - 1`` (F frames per episode), so its files do not
depend on the worker count or on what ran before.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import queue
import shutil
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from paddysim.dataset import GENERATOR_VERSION
from paddysim.dataset.episode import Job, record_path, render_episode
from paddysim.dataset.summary import load_records, write_summary
from paddysim.util.fileio import write_json_atomic
from perception.errors import InputError

FORMATS = ("yolo", "voc", "coco")
_SINGLE_THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
                      "MKL_NUM_THREADS": "1", "LP_NUM_THREADS": "1"}


@dataclass(frozen=True)
class Settings:
    """A dataset's settings: image count, seed, size (px), formats, crops on/off,
    frames per episode and look-alike episodes on/off. Two runs with equal settings
    write identical files."""

    images: int
    seed: int = 0
    width: int = 640
    height: int = 480
    formats: tuple[str, ...] = FORMATS
    crops: bool = False
    frames_per_episode: int = 10
    lookalikes: bool = False  # episodes of look-alike actors (randomize._lookalike)

    @property
    def episodes(self) -> int:
        return -(-self.images // self.frames_per_episode)

    def jobs(self) -> list[Job]:
        digits = max(6, len(str(self.images - 1)))
        f = self.frames_per_episode
        return [Job(self.seed, i, i * f, min(f, self.images - i * f), self.width, self.height,
                    digits, self.formats, self.crops, self.lookalikes)
                for i in range(self.episodes)]

    def to_json(self) -> dict:
        data = {"version": GENERATOR_VERSION, **asdict(self), "formats": list(self.formats)}
        if not self.lookalikes:  # the settings.json of a plain dataset reads as before
            del data["lookalikes"]
        return data


@dataclass(frozen=True)
class Result:
    """What a run did: images in the dataset, images rendered now, seconds, rate."""

    images: int
    rendered: int
    seconds: float

    @property
    def images_per_second(self) -> float:
        return self.rendered / self.seconds if self.seconds > 0 else 0.0


def _check_folder(out: Path, settings: Settings) -> None:
    """Refuse a folder that holds something else or a dataset made with other settings."""
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a folder")
    pinned = out / "meta" / "settings.json"
    if pinned.is_file():
        try:
            before = json.loads(pinned.read_text())
        except ValueError:
            raise InputError(f"{pinned}: not valid JSON; remove the folder or use another "
                             "--out") from None
        if before != settings.to_json():
            diff = ", ".join(f"{k}: {before.get(k)!r} → {v!r}"
                             for k, v in settings.to_json().items() if before.get(k) != v)
            raise InputError(f"--out {out}: holds a dataset made with other settings ({diff}); "
                             "rerun with the same flags to resume, or use another folder")
    elif out.is_dir() and any(out.iterdir()):
        raise InputError(f"--out {out}: the folder is not empty and holds no paddysim dataset "
                         "(no meta/settings.json); use an empty or new folder")


def _worker(jobs: mp.Queue, results: mp.Queue, out: str, parent: int) -> None:
    """A worker process: render episodes from ``jobs`` until a ``None``, or until the
    parent process ``parent`` is gone (killed: the next run resumes)."""
    import signal
    import traceback

    import cv2

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C: the parent stops the workers
    cv2.setNumThreads(1)
    try:
        while os.getppid() == parent and (job := jobs.get()) is not None:
            try:
                record = render_episode(job, Path(out))
            except BaseException:
                results.put(("error", job.index, traceback.format_exc()))
                return
            results.put(("done", job.index, len(record["images"])))
    finally:
        from paddysim.world.meshes import ObjCache

        if ObjCache._dir is not None:
            shutil.rmtree(ObjCache._dir, ignore_errors=True)


def _progress_bar(total: int, done: int, quiet: bool):
    if quiet or not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=done, unit="img", desc="dataset", smoothing=0.1)


def _run_parallel(pending: list[Job], out: Path, workers: int, bar) -> None:
    ctx = mp.get_context("spawn")
    saved = {k: os.environ.get(k) for k in _SINGLE_THREAD_ENV}
    for k, v in _SINGLE_THREAD_ENV.items():  # children inherit these at spawn
        os.environ.setdefault(k, v)
    jobs: mp.Queue = ctx.Queue()
    results: mp.Queue = ctx.Queue()
    for job in pending:
        jobs.put(job)
    procs = [ctx.Process(target=_worker, args=(jobs, results, str(out), os.getpid()),
                         daemon=True) for _ in range(workers)]
    try:
        for proc in procs:
            proc.start()
            jobs.put(None)
        remaining = len(pending)
        while remaining:
            try:
                kind, index, payload = results.get(timeout=1.0)
            except queue.Empty:
                dead = [pr for pr in procs if pr.exitcode not in (None, 0)]
                if dead:
                    raise RuntimeError(f"a dataset worker died (exit code {dead[0].exitcode})"
                                       ) from None
                continue
            if kind == "error":
                raise RuntimeError(f"episode {index} failed in a worker:\n{payload}")
            remaining -= 1
            if bar is not None:
                bar.update(payload)
        for proc in procs:
            proc.join(timeout=30)
    finally:
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
                proc.join(timeout=5)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def generate(out: str | os.PathLike, settings: Settings, workers: int = 1,
             quiet: bool = False) -> Result:
    """Render the dataset ``settings`` describes into ``out`` (resuming a partial one)."""
    out = Path(out)
    bad = [f for f in settings.formats if f not in FORMATS]
    if bad or not settings.formats:
        raise InputError(f"--format: {', '.join(bad) or '(empty)'} not among "
                         f"{', '.join(FORMATS)}")
    _check_folder(out, settings)
    (out / "meta").mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "meta" / "settings.json", settings.to_json())
    all_jobs = settings.jobs()
    pending = [j for j in all_jobs if not record_path(out, j.index).is_file()]
    done_images = sum(j.frames for j in all_jobs) - sum(j.frames for j in pending)
    bar = _progress_bar(settings.images, done_images, quiet)
    start = time.perf_counter()
    try:
        if workers <= 1 or len(pending) <= 1:
            for job in pending:
                record = render_episode(job, out)
                if bar is not None:
                    bar.update(len(record["images"]))
        else:
            _run_parallel(pending, out, min(workers, len(pending)), bar)
    finally:
        if bar is not None:
            bar.close()
    seconds = time.perf_counter() - start
    write_summary(out, load_records(out, settings.episodes), settings.to_json())
    return Result(settings.images, settings.images - done_images, seconds)
