"""Perception beside the renderer: frame t is detected and tracked in a worker process
while the main process renders frame t + 1 (``RunOptions.overlap``).

Both implementations share one interface: ``submit(frame, gts)`` hands a frame over and
returns the frames whose perception is done (in order, as ``(frame, gts, result)``);
``flush()`` returns the rest; ``timing_ms()``, ``kind``, ``tracker`` and ``encoder_name``
describe the pipeline. :class:`InlinePerception` runs it in the caller.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections import deque
from dataclasses import replace

import numpy as np

from paddysim.camera import Frame
from paddysim.pipeline import PerceptionPipeline, build
from perception.errors import InputError

_EMPTY = np.zeros((0, 0), np.float32)


class InlinePerception:
    """The pipeline in this process: every submitted frame comes straight back."""

    def __init__(self, pipeline: PerceptionPipeline) -> None:
        self.pipeline = pipeline
        self.kind, self.tracker = pipeline.kind, pipeline.tracker
        self.encoder_name = pipeline.encoder_name
        self.tracker_kind = pipeline.config["tracker"]["kind"]

    def submit(self, frame: Frame, gts: list) -> list[tuple]:
        return [(frame, gts, self.pipeline(frame, gts))]

    def flush(self) -> list[tuple]:
        return []

    def timing_ms(self) -> dict[str, float]:
        return self.pipeline.timing_ms()

    def close(self) -> None:
        pass


def _worker(conn, config: dict, seed: int, threads: int) -> None:
    os.environ.setdefault("OMP_NUM_THREADS", str(threads))
    try:
        import torch

        torch.set_num_threads(threads)
    except ImportError:
        pass
    try:
        pipeline = build(config, seed)
    except InputError as err:
        conn.send(("error", str(err)))
        return
    conn.send(("ready", (pipeline.kind, pipeline.tracker is not None, pipeline.encoder_name)))
    while True:
        msg = conn.recv()
        if msg is None:
            conn.send(("timing", pipeline.timing_ms()))
            return
        frame, gts = msg
        conn.send(("result", pipeline(frame, gts)))


class OverlappedPerception:
    """The pipeline in a worker process, one frame in flight: while it works on frame t
    the caller renders frame t + 1."""

    def __init__(self, config: dict, seed: int, threads: int = 1) -> None:
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_worker, args=(child, config, seed, threads),
                                 daemon=True)
        self._proc.start()
        status, payload = self._conn.recv()
        if status == "error":
            self._proc.join()
            raise InputError(payload)
        self.kind, has_tracker, self.encoder_name = payload
        self.tracker = has_tracker or None
        self.tracker_kind = config["tracker"]["kind"]
        self._pending: deque[tuple] = deque()
        self._timing: dict[str, float] = {}

    def _collect(self) -> tuple:
        frame, gts = self._pending.popleft()
        status, result = self._conn.recv()
        assert status == "result"
        return frame, gts, result

    def submit(self, frame: Frame, gts: list) -> list[tuple]:
        done = [self._collect()] if self._pending else []
        # the worker needs the image and the camera, not the mask and depth (2.4 MB less)
        self._conn.send((replace(frame, seg=_EMPTY, depth_buffer=_EMPTY), gts))
        self._pending.append((frame, gts))
        return done

    def flush(self) -> list[tuple]:
        return [self._collect() for _ in range(len(self._pending))]

    def timing_ms(self) -> dict[str, float]:
        return self._timing

    def close(self) -> None:
        if self._proc.is_alive():
            try:
                self._conn.send(None)
                status, payload = self._conn.recv()
                if status == "timing":
                    self._timing = payload
            except (EOFError, OSError):
                pass
            self._proc.join(timeout=10)
        if self._proc.is_alive():
            self._proc.terminate()
