"""Perception beside the renderer: frame t is detected and tracked in a worker process
while the main process renders frame t + 1 (``paddysim run --overlap``, the default).

:class:`OverlappedPerception` is a :class:`paddysim.loop.stage.PerceptionStage`. An error in the
worker (a bad setting, a plug-in that raises or returns the wrong thing) comes back as an
:class:`~perception.errors.InputError` with its message — which names the plug-in — or,
for any other exception, with its type, message and the worker's last traceback line;
never as a bare broken pipe.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time
import traceback
from collections import deque
from dataclasses import replace

import numpy as np

from paddysim.sensors.camera import Frame
from perception.clitools import CheckFailed
from perception.errors import InputError

_EMPTY = np.zeros((0, 0), np.float32)


class PerceptionWorkerError(CheckFailed):
    """The perception worker failed with an exception that is not bad input."""


def _describe(err: BaseException) -> tuple[str, str]:
    if isinstance(err, InputError):
        return "input", str(err)
    where = traceback.extract_tb(err.__traceback__)[-1:] if err.__traceback__ else []
    at = f" (at {where[0].filename}:{where[0].lineno})" if where else ""
    return "crash", f"perception worker: {type(err).__name__}: {err}{at}"


def _worker(conn, config: dict, seed: int, threads: int) -> None:
    os.environ.setdefault("OMP_NUM_THREADS", str(threads))
    try:
        import torch

        torch.set_num_threads(threads)
    except ImportError:
        pass
    from paddysim.loop.pipeline import build

    try:
        pipeline = build(config, seed)
    except Exception as err:  # noqa: BLE001 - reported to the parent, which raises it
        conn.send(("error", _describe(err)))
        return
    conn.send(("ready", pipeline.info))
    # this core's time per frame: busy (receiving, perceiving, sending) and idle (waiting
    # for the next frame); the first wait (the parent rendering frame 1) is not counted
    busy = idle = 0.0
    frames = 0
    tick = None
    while True:
        msg = conn.recv()
        now = time.perf_counter()
        if tick is not None:
            idle += now - tick
        if msg is None:
            per = 1000 / max(frames, 1)
            conn.send(("timing", {**pipeline.timing_ms(),
                                  "worker_ms": {"busy": round(busy * per, 2),
                                                "idle": round(idle * per, 2)}}))
            return
        frame, gts = msg
        try:
            conn.send(("result", pipeline(frame, gts)))
        except Exception as err:  # noqa: BLE001 - reported to the parent, which raises it
            conn.send(("error", _describe(err)))
            return
        tick = time.perf_counter()
        busy += tick - now
        frames += 1


def _raise(payload: tuple[str, str]) -> None:
    kind, message = payload
    if kind == "input":
        raise InputError(message)
    raise PerceptionWorkerError(message)


class OverlappedPerception:
    """The pipeline in a worker process, one frame in flight: while it works on frame t
    the caller renders frame t + 1."""

    overlapped = True

    def __init__(self, config: dict, seed: int, threads: int = 1) -> None:
        from paddysim.loop import pipeline

        self.settings = pipeline.recorded_settings(pipeline.merge_config(config))
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_worker, args=(child, config, seed, threads),
                                 daemon=True)
        self._proc.start()
        child.close()
        status, payload = self._receive()
        if status == "error":
            self._proc.join(timeout=10)
            _raise(payload)
        self.info = dict(payload)
        self._pending: deque[tuple] = deque()
        self._timing: dict[str, float] = {}

    def _receive(self) -> tuple:
        try:
            return self._conn.recv()
        except (EOFError, OSError):
            self._proc.join(timeout=5)
            raise PerceptionWorkerError(
                f"the perception worker process ended without a word (exit code "
                f"{self._proc.exitcode}); run again with --no-overlap to see the error "
                "in this process") from None

    def _collect(self) -> tuple:
        frame, gts = self._pending.popleft()
        status, result = self._receive()
        if status == "error":
            self._pending.clear()
            _raise(result)
        return frame, gts, result

    def submit(self, frame: Frame, gts: list) -> list[tuple]:
        done = [self._collect()] if self._pending else []
        # the worker needs the image and the camera, not the mask and depth (2.4 MB less)
        try:
            self._conn.send((replace(frame, seg=_EMPTY, depth_buffer=_EMPTY), gts))
        except (BrokenPipeError, OSError):
            status, payload = self._receive()  # the worker's own error, if it sent one
            if status == "error":
                _raise(payload)
            raise PerceptionWorkerError("the perception worker process went away") from None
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
