"""Where the runs of a sweep execute. Both backends take the same :class:`RunSpec` list
and yield the same rows (see :mod:`paddysim.sweep.worker`) as runs finish, in any order.

- :class:`LocalBackend` (default): ``workers`` runs at a time, each in a fresh process
  (``python -m paddysim.sweep.worker``, one BLAS/torch thread), so a run that crashes the
  interpreter, leaks or hangs (``timeout``) costs that run only.
- :class:`RayBackend`: the same run function as Ray tasks of one CPU each (in Ray workers
  that take several runs each), on the cluster
  at ``address`` or on a local Ray instance of ``workers`` CPUs. Ray is an optional extra
  (``pip install 'paddysim[ray]'``), imported only here and only when chosen. On a cluster
  the package must be installed on every node; the rows come back to this machine, the
  run folders (report.json) are written where the task ran.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait

from paddysim.sweep.grid import RunSpec
from paddysim.sweep.worker import THREAD_VARIABLES, failed_row, run_one, worker_env
from perception.errors import InputError

STDERR_TAIL = 400  # characters of a dead worker's stderr kept in the error column


class LocalBackend:
    """A pool of ``workers`` run slots on this machine, one fresh process per run.

    The work unit is the class's: ``worker_module`` (run as ``python -m``, reading one
    spec's JSON on stdin, printing its row's JSON last) and ``failed`` (the row of a spec
    that produced none); a subclass runs another unit (the benchmark's episodes)."""

    name = "local"
    worker_module = "paddysim.sweep.worker"
    failed = staticmethod(failed_row)

    def __init__(self, workers: int | None = None, timeout: float | None = None) -> None:
        self.workers = max(1, int(workers or os.cpu_count() or 1))
        self.timeout = timeout
        self._procs: set[subprocess.Popen] = set()
        self._lock = threading.Lock()
        self._stopping = False

    def run(self, specs: Sequence[RunSpec]) -> Iterator[dict]:
        """Rows as the runs finish; closing the iterator (or an exception in the caller)
        stops the workers still running."""
        self._stopping = False
        pool = ThreadPoolExecutor(max_workers=self.workers, thread_name_prefix="sweep")
        futures: dict[Future, RunSpec] = {pool.submit(self.run_spec, s): s for s in specs}
        try:
            pending = set(futures)
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    try:
                        yield fut.result()
                    except Exception as err:  # noqa: BLE001 - recorded, not fatal
                        yield self.failed(futures[fut], f"sweep backend: {err!r}")
        finally:
            self._stopping = True
            for fut in futures:
                fut.cancel()
            self._kill_all()
            pool.shutdown(wait=True, cancel_futures=True)

    def run_spec(self, spec: RunSpec) -> dict:
        """One run in a fresh worker process; its row (a failed row if the process died,
        printed no row or ran past the timeout)."""
        if self._stopping:
            return self.failed(spec, "stopped before this run started")
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-m", self.worker_module],
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, env=worker_env(),
                                start_new_session=True)
        with self._lock:
            self._procs.add(proc)
        try:
            out, err = proc.communicate(json.dumps(spec.to_json()).encode(), self.timeout)
        except subprocess.TimeoutExpired:
            _kill(proc)
            proc.communicate()
            return self.failed(spec, f"timed out after {self.timeout:g} s (killed)",
                               time.perf_counter() - t0)
        finally:
            with self._lock:
                self._procs.discard(proc)
        lines = [ln for ln in out.decode("utf-8", "replace").splitlines() if ln.strip()]
        if proc.returncode == 0 and lines:
            try:
                return json.loads(lines[-1])
            except json.JSONDecodeError:
                pass
        tail = " ".join(err.decode("utf-8", "replace").split())[-STDERR_TAIL:]
        why = (f"killed by signal {-proc.returncode}" if proc.returncode < 0
               else f"exit code {proc.returncode}")
        return self.failed(spec, f"worker process died ({why}) without a row; stderr: {tail}",
                           time.perf_counter() - t0)

    def _kill_all(self) -> None:
        with self._lock:
            procs = list(self._procs)
        for proc in procs:
            _kill(proc)


def _kill(proc: subprocess.Popen) -> None:
    """End a worker and anything it started (its own session)."""
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        proc.kill()


def ray_available() -> bool:
    """Whether ``import ray`` works here."""
    import importlib.util

    return importlib.util.find_spec("ray") is not None


def require_ray():
    """The ray module, or an InputError that says how to install it."""
    try:
        import ray
    except ImportError:
        raise InputError("--backend ray: Ray is not installed here; install the optional "
                         "extra with `pip install 'paddysim[ray]'` (or `pip install ray`), "
                         "or use --backend local") from None
    return ray


class RayBackend:
    """Runs as Ray tasks (one CPU each) on ``address``'s cluster or a local Ray instance
    of ``workers`` CPUs; ``workers`` also caps the tasks in flight when given.
    ``tasks_per_worker``: runs one Ray worker process takes before Ray replaces it
    (``max_calls``); the variables that pin threads are set before a worker loads numpy.
    Reusing workers saves the process start and imports per run (the local backend pays
    them for its isolation); replacing them now and then bounds what a leak can grow to;
    1 gives every run a fresh process. ``task_function`` (a spec's JSON → its row) and
    ``failed`` are the work unit, as :class:`LocalBackend`'s."""

    name = "ray"
    task_function = staticmethod(run_one)
    failed = staticmethod(failed_row)

    def __init__(self, workers: int | None = None, address: str | None = None,
                 tasks_per_worker: int = 25) -> None:
        self.ray = require_ray()
        self.workers = int(workers) if workers else None
        self.address = address
        self.tasks_per_worker = max(1, int(tasks_per_worker))
        self.start_s = 0.0

    def start(self) -> bool:
        """Connect (or start a local instance) unless Ray is running in this process
        already; True when this call started it (``start_s``: how long it took)."""
        ray = self.ray
        if ray.is_initialized():
            return False
        import logging

        t0 = time.perf_counter()
        env = {"env_vars": dict(THREAD_VARIABLES)}
        kwargs: dict = {"runtime_env": env, "logging_level": logging.WARNING,
                        "log_to_driver": False}
        try:
            if self.address:
                ray.init(address=self.address, **kwargs)
            else:
                ray.init(num_cpus=self.workers or os.cpu_count() or 1,
                         include_dashboard=False, **kwargs)
        except Exception as err:  # noqa: BLE001 - a connection failure is bad input
            where = f"the cluster at {self.address}" if self.address else "a local instance"
            raise InputError(f"--backend ray: could not start or join {where}: {err}") from None
        self.start_s = time.perf_counter() - t0
        return True

    def run(self, specs: Sequence[RunSpec]) -> Iterator[dict]:
        """Rows as the tasks finish (a task that died: a failed row)."""
        ray = self.ray
        started = self.start()
        task = ray.remote(num_cpus=1, max_calls=self.tasks_per_worker)(self.task_function)
        queue = list(reversed(specs))
        limit = self.workers if self.address and self.workers else len(specs)
        in_flight: dict = {}
        try:
            while queue or in_flight:
                while queue and len(in_flight) < max(1, limit):
                    spec = queue.pop()
                    in_flight[task.remote(spec.to_json())] = spec
                done, _ = ray.wait(list(in_flight), num_returns=1)
                for ref in done:
                    spec = in_flight.pop(ref)
                    try:
                        yield ray.get(ref)
                    except Exception as err:  # noqa: BLE001 - a dead task is one failed run
                        last = (str(err).strip().splitlines() or [""])[-1]
                        yield self.failed(spec, f"ray task failed: {type(err).__name__}: {last}")
        finally:
            for ref in in_flight:
                try:
                    ray.cancel(ref, force=True)
                except Exception:  # noqa: BLE001, S110 - best effort on the way out
                    pass
            if started:
                self.stop()

    def stop(self) -> None:
        """Disconnect (and end the local instance this process started)."""
        if self.ray.is_initialized():
            self.ray.shutdown()


def make_backend(kind: str, workers: int | None = None, address: str | None = None,
                 timeout: float | None = None):
    """The backend named ``kind`` (``local`` or ``ray``)."""
    if kind == "local":
        if address:
            raise InputError("--address joins a Ray cluster; it needs --backend ray")
        return LocalBackend(workers, timeout)
    if kind == "ray":
        if timeout:
            raise InputError("--timeout applies to --backend local only")
        return RayBackend(workers, address)
    raise InputError(f"--backend {kind!r}: expected local or ray")
