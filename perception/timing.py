"""Wall-clock samples for the benchmarks: several callables timed in alternation, so that a
change of load on a shared host falls on each of them alike."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence


def ms(call: Callable[[], object]) -> float:
    """Milliseconds one ``call()`` takes."""
    t0 = time.perf_counter()
    call()
    return (time.perf_counter() - t0) * 1000.0


def warm_up(calls: Sequence[Callable[[], object]], times: int) -> None:
    """Each of ``calls`` ``times`` times, untimed (caches, allocators, lazy set-up)."""
    for call in calls:
        for _ in range(times):
            call()


def alternating(calls: Sequence[Callable[[], object]], repeats: int) -> list[list[float]]:
    """ms samples of each of ``calls``: each once in turn, ``repeats`` times over; one list
    of ``repeats`` samples per call, in the order given."""
    samples: list[list[float]] = [[] for _ in calls]
    for _ in range(repeats):
        for i, call in enumerate(calls):
            samples[i].append(ms(call))
    return samples
