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

from collections.abc import Iterator, Sequence

from paddysim.hazard.benchmark_episode import EpisodeSpec, failed_row, run_episode_spec
from paddysim.sweep.backends import LocalBackend, RayBackend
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
    worker_module = "paddysim.hazard.benchmark_worker"
    failed = staticmethod(failed_row)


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
