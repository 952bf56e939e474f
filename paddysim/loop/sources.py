"""Where the closed loop's frames come from: :class:`WorldSource` steps the world and
renders each camera frame with its ground truth; a replay
(:class:`paddysim.loop.replay.RecordedSource`) reads a recorded run's instead.

A source has ``frames(n)`` (an iterator of ``(frame, ground_truth)``; ``frame`` has at
least ``index`` from 0, and ``rgb`` when ``has_images``), ``frame_limit(n)`` (how many it
can give of ``n`` asked), ``timing()`` (its keys of ``report.json``'s ``timing``) and
``close()``.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any, Protocol

import numpy as np

from paddysim.scenario import Scenario
from paddysim.sensors import groundtruth


class FrameSource(Protocol):
    """See the module doc."""

    has_images: bool

    def frames(self, n: int) -> Iterator[tuple[Any, list]]: ...

    def frame_limit(self, n: int) -> int: ...

    def timing(self) -> dict[str, float]: ...

    def close(self) -> None: ...


class WorldSource:
    """The simulated world: fixed-step physics, a render at the camera's rate."""

    has_images = True

    def __init__(self, scenario: Scenario) -> None:
        from paddysim.world.world import World

        self.scenario = scenario
        self.world = World(scenario)
        self.render_s: list[float] = []
        self.step_s: list[float] = []
        self.gt_s: list[float] = []

    def frame_limit(self, n: int) -> int:
        return n

    def frames(self, n: int) -> Iterator[tuple[Any, list]]:
        world = self.world
        period = 1.0 / float(self.scenario.data["camera"]["rate"])
        next_frame_t = 0.0
        for _ in range(n):
            while world.t + 1e-9 < next_frame_t:
                t0 = time.perf_counter()
                world.step()
                self.step_s.append(time.perf_counter() - t0)
            next_frame_t += period
            t0 = time.perf_counter()
            frame = world.render()
            self.render_s.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            gts = groundtruth.compute(frame, world.actors, world.uid_to_actor)
            self.gt_s.append(time.perf_counter() - t0)
            yield frame, gts

    def timing(self) -> dict[str, float]:
        r = self.render_s or [0.0]
        return {
            "render_fps": round(len(self.render_s) / max(sum(self.render_s), 1e-9), 2),
            "render_ms": round(1000 * float(np.median(r)), 2),
            "sim_step_ms": round(1000 * float(np.median(self.step_s)), 4) if self.step_s else 0.0,
            "gt_ms": round(1000 * float(np.median(self.gt_s or [0.0])), 2),
        }

    def close(self) -> None:
        self.world.close()
