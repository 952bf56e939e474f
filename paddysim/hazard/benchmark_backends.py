"""Where benchmark episodes run: the sweep's backends with the episode as the work unit.

- ``serial``: one after another in this process (tests, debugging, one core);
- ``process``: ``workers`` long-lived ``python -m paddysim.hazard.benchmark_worker``
  processes with one BLAS/torch thread each (the sweep's worker environment), each running
  episodes one after another and replaced after ``episodes_per_process`` of them; an
  episode whose process dies is a failed row, and the next one gets a fresh process;
- ``ray``: the sweep's :class:`~paddysim.sweep.backends.RayBackend` (a local instance or
  the cluster at ``address``), each episode a Ray task of one CPU.

Every backend takes :class:`~paddysim.hazard.benchmark_episode.EpisodeSpec` items and
yields their rows as they finish, in any order; a dead worker or task is a failed row.
"""

from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator, Sequence

from paddysim.hazard.benchmark_episode import EpisodeSpec, failed_row, run_episode_spec
from paddysim.sweep.backends import STDERR_TAIL, RayBackend, _kill
from paddysim.sweep.worker import worker_env
from perception.errors import InputError

BACKENDS = ("serial", "process", "ray")


class SerialBackend:
    """Episodes one after another in this process."""

    name = "serial"

    def run(self, specs: Sequence[EpisodeSpec]) -> Iterator[dict]:
        for spec in specs:
            yield run_episode_spec(spec)


class ProcessBackend:
    """``workers`` worker processes on this machine, each running episodes one after
    another (the process start and the imports, about 3 s, are paid once per process, not
    per episode) and replaced after ``episodes_per_process`` of them, which bounds what a
    leak can grow to. A process that dies costs the episode it was running (a failed row
    with the tail of its stderr); closing the iterator kills the processes."""

    name = "process"
    worker_module = "paddysim.hazard.benchmark_worker"
    episodes_per_process = 20

    def __init__(self, workers: int | None = None) -> None:
        self.workers = max(1, int(workers or os.cpu_count() or 1))
        self._procs: set[subprocess.Popen] = set()
        self._lock = threading.Lock()
        self._stopping = threading.Event()

    def run(self, specs: Sequence[EpisodeSpec]) -> Iterator[dict]:
        todo: queue.SimpleQueue = queue.SimpleQueue()
        for spec in specs:
            todo.put(spec)
        rows: queue.SimpleQueue = queue.SimpleQueue()
        self._stopping.clear()
        threads = [threading.Thread(target=self._serve, args=(todo, rows), daemon=True,
                                    name=f"benchmark-{i}")
                   for i in range(min(self.workers, len(specs)))]
        for thread in threads:
            thread.start()
        try:
            for _ in range(len(specs)):
                yield rows.get()
        finally:
            self._stopping.set()
            with self._lock:
                procs = list(self._procs)
            for proc in procs:
                _kill(proc)
            for thread in threads:
                thread.join(timeout=30)

    def _serve(self, todo: queue.SimpleQueue, rows: queue.SimpleQueue) -> None:
        """One slot: take specs until none is left, each in this slot's worker process."""
        worker: _Worker | None = None
        try:
            while not self._stopping.is_set():
                try:
                    spec = todo.get_nowait()
                except queue.Empty:
                    return
                try:
                    if worker is not None and worker.episodes >= self.episodes_per_process:
                        self._retire(worker)
                        worker = None
                    if worker is None:
                        worker = _Worker(self.worker_module)
                        with self._lock:
                            self._procs.add(worker.proc)
                    row = worker.episode(spec)
                    if row is None:  # the process died: its episode is a failed row
                        row = failed_row(spec, worker.death(), worker.last_wall_s)
                        self._retire(worker)
                        worker = None
                except Exception as err:  # noqa: BLE001 - recorded, the slot goes on
                    row = failed_row(spec, f"benchmark backend: {err!r}")
                    if worker is not None:
                        _kill(worker.proc)
                        self._retire(worker)
                        worker = None
                rows.put(row)
        finally:
            if worker is not None:
                self._retire(worker)

    def _retire(self, worker: _Worker) -> None:
        """End ``worker``'s process and forget it."""
        worker.close()
        with self._lock:
            self._procs.discard(worker.proc)


class _Worker:
    """One ``python -m MODULE`` worker process: a spec's JSON line in, its row's line out."""

    def __init__(self, module: str) -> None:
        self.stderr = tempfile.TemporaryFile()
        self.proc = subprocess.Popen([sys.executable, "-m", module], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=self.stderr,
                                     env=worker_env(), start_new_session=True, text=True,
                                     encoding="utf-8", bufsize=1)
        self.episodes = 0
        self.last_wall_s = 0.0

    def episode(self, spec: EpisodeSpec) -> dict | None:
        """The row of ``spec`` run in this process; None when the process died first."""
        t0 = time.perf_counter()
        self.episodes += 1
        try:
            self.proc.stdin.write(json.dumps(spec.to_json()) + "\n")
            self.proc.stdin.flush()
            line = self.proc.stdout.readline()
        except (BrokenPipeError, OSError, ValueError):
            line = ""
        self.last_wall_s = time.perf_counter() - t0
        if not line.strip():
            return None
        try:
            return json.loads(line)
        except json.JSONDecodeError:
            return None

    def death(self) -> str:
        """Why the process gave no row: its exit status and the tail of its stderr."""
        try:
            code = self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            _kill(self.proc)
            code = self.proc.wait()
        self.stderr.seek(0, os.SEEK_END)
        self.stderr.seek(max(0, self.stderr.tell() - 4 * STDERR_TAIL))
        tail = " ".join(self.stderr.read().decode("utf-8", "replace").split())[-STDERR_TAIL:]
        why = f"killed by signal {-code}" if code < 0 else f"exit code {code}"
        return f"worker process died ({why}) without a row; stderr: {tail}"

    def close(self) -> None:
        """End the process: stdin closed (it exits after its episode), killed if it hangs."""
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            _kill(self.proc)
            self.proc.wait()
        self.stderr.close()


class EpisodeRayBackend(RayBackend):
    """The sweep's Ray backend, one task per episode."""

    task_function = staticmethod(run_episode_spec)
    failed = staticmethod(failed_row)


def make_backend(kind: str, workers: int | None = None, address: str | None = None):
    """The backend named ``kind`` (one of :data:`BACKENDS`)."""
    if address and kind != "ray":
        raise InputError("--address joins a Ray cluster; it needs --backend ray")
    if kind == "serial":
        return SerialBackend()
    if kind == "process":
        return ProcessBackend(workers)
    if kind == "ray":
        return EpisodeRayBackend(workers, address)
    raise InputError(f"--backend {kind!r}: expected one of {', '.join(BACKENDS)}")
