"""Where benchmark episodes run: the sweep's backends with the episode as the work unit.

- ``serial``: one after another in this process (tests, debugging, one core);
- ``process``: the sweep's :class:`~paddysim.sweep.backends.LocalBackend` pool, each
  episode in a fresh ``python -m paddysim.hazard.benchmark_worker`` process with one
  BLAS/torch thread (the sweep's worker environment), ``workers`` at a time;
- ``ray``: the sweep's :class:`~paddysim.sweep.backends.RayBackend` (a local instance or
  the cluster at ``address``), each episode a Ray task of one CPU.

Every backend takes :class:`~paddysim.hazard.benchmark_episode.EpisodeSpec` items and
yields their rows as they finish, in any order; a dead worker or task is a failed row.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence

from paddysim.hazard.benchmark_episode import EpisodeSpec, failed_row, run_episode_spec
from paddysim.sweep.backends import STDERR_TAIL, LocalBackend, RayBackend, _kill
from paddysim.sweep.worker import worker_env
from perception.errors import InputError

BACKENDS = ("serial", "process", "ray")


class SerialBackend:
    """Episodes one after another in this process."""

    name = "serial"

    def run(self, specs: Sequence[EpisodeSpec]) -> Iterator[dict]:
        for spec in specs:
            yield run_episode_spec(spec)


class ProcessBackend(LocalBackend):
    """The sweep's local pool, running episodes instead of closed-loop runs."""

    name = "process"

    def run_spec(self, spec: EpisodeSpec) -> dict:  # type: ignore[override]
        if self._stopping:
            return failed_row(spec, "benchmark stopped before this episode started")
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-m", "paddysim.hazard.benchmark_worker"],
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
            return failed_row(spec, f"timed out after {self.timeout:g} s (killed)",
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
        return failed_row(spec, f"worker process died (exit {proc.returncode}) without a "
                          f"row; stderr: {tail}", time.perf_counter() - t0)


class EpisodeRayBackend(RayBackend):
    """The sweep's Ray backend, one task per episode."""

    def run(self, specs: Sequence[EpisodeSpec]) -> Iterator[dict]:  # type: ignore[override]
        ray = self.ray
        started = self.start()
        task = ray.remote(num_cpus=1, max_calls=self.tasks_per_worker)(run_episode_spec)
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
                    except Exception as err:  # noqa: BLE001 - a dead task is one failed row
                        last = (str(err).strip().splitlines() or [""])[-1]
                        yield failed_row(spec, f"ray task failed: {type(err).__name__}: {last}")
        finally:
            for ref in in_flight:
                try:
                    ray.cancel(ref, force=True)
                except Exception:  # noqa: BLE001, S110 - best effort on the way out
                    pass
            if started:
                self.stop()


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
