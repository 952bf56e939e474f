"""What the two command lines (``paddysim``, ``perception``) share: running a parsed
sub-command with the project's exit codes, positive-number flags, and the scoring flags
with their defaults (:data:`perception.score_defaults.MIN_VISIBILITY`, ``MIN_HEIGHT``).
Light at import (no numpy): both parsers are built from it.

Exit codes: 0 ok, 1 a check failed, 2 bad input (:class:`~perception.errors.InputError`:
one clear paragraph, no traceback), 130 interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import sys
import threading
from collections.abc import Callable

from perception.errors import InputError
from perception.score_defaults import MIN_HEIGHT, MIN_VISIBILITY


class CheckFailed(Exception):
    """A run that could not finish for a reason that is not bad input (exit code 1)."""


def parse(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace | int:
    """``parser.parse_args(argv)``, or the exit code argparse chose (2 for a bad flag, after
    its one-line message; 0 for ``--help``) instead of raising SystemExit."""
    try:
        return parser.parse_args(argv)
    except SystemExit as stop:
        return stop.code if isinstance(stop.code, int) else 2


def run_cli(prog: str, parser: argparse.ArgumentParser, argv: list[str] | None) -> int:
    """Parse ``argv`` and :func:`dispatch` it: the whole of a ``main``."""
    args = parse(parser, argv)
    if isinstance(args, int):
        return args
    with _terminate_as_interrupt():
        return dispatch(prog, args)


@contextlib.contextmanager
def _terminate_as_interrupt():
    """SIGTERM (``kill``, a CI timeout) raises KeyboardInterrupt while a command runs, so
    that its clean-up runs as for Ctrl-C: staged run folders and temporary files go, and
    what was there before stays. Only the main thread may set a handler."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    owner = os.getpid()

    def interrupt(signum, frame):
        if os.getpid() != owner:  # a forked worker inherited it: die as the default would
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGTERM)
            return
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def dispatch(prog: str, args: argparse.Namespace) -> int:
    """Run ``args.func(args)``; InputError → its message and exit 2, a failed check → 1."""
    try:
        return int(args.func(args) or 0)
    except InputError as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return err.exit_code
    except CheckFailed as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # the reader went away (e.g. `| head`): not an error of ours
        sys.stderr.close()
        return 0


def lazy(module: str, name: str = "main") -> Callable[[argparse.Namespace], int]:
    """A sub-command's ``func`` that imports ``module`` only when the command runs, so
    that building the parser loads no heavy module."""

    def run(args: argparse.Namespace) -> int:
        import importlib

        return getattr(importlib.import_module(module), name)(args)

    return run


def positive(kind: type) -> Callable[[str], object]:
    """An argparse ``type`` for a number of ``kind`` (int or float) above 0."""

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a {kind.__name__}, got {text!r}") from None
        if not math.isfinite(value) or value <= 0:
            raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
        return value

    return parse


def bounded(kind: type, minimum: float | None = None,
            maximum: float | None = None) -> Callable[[str], object]:
    """An argparse ``type`` for a finite number of ``kind`` (int or float) within
    ``[minimum, maximum]`` (an end left None is open)."""
    allowed = " and ".join(part for part in (
        f">= {minimum:g}" if minimum is not None else "",
        f"<= {maximum:g}" if maximum is not None else "") if part) or "finite"

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {'an integer' if kind is int else 'a number'}"
                                             f", got {text!r}") from None
        if not math.isfinite(value) or (minimum is not None and value < minimum) \
                or (maximum is not None and value > maximum):
            raise argparse.ArgumentTypeError(f"expected a number {allowed}, got {text!r}")
        return value

    return parse


#: a seed: an integer 0 or more
seed = bounded(int, 0)
#: a share or probability: a number from 0 to 1
fraction = bounded(float, 0.0, 1.0)


def non_negative(text: str) -> float:
    """An argparse ``type`` for a finite float 0 or more."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


def add_scoring_arguments(p: argparse.ArgumentParser) -> None:
    """``--min-visibility F`` and ``--min-height PX``: ground truth below is don't-care."""
    p.add_argument("--min-visibility", type=non_negative, default=MIN_VISIBILITY, metavar="F",
                   help=f"scoring: GT visible below this fraction is don't-care (default "
                        f"{MIN_VISIBILITY})")
    p.add_argument("--min-height", type=non_negative, default=MIN_HEIGHT, metavar="PX",
                   help=f"scoring: GT lower than this many pixels is don't-care (default "
                        f"{MIN_HEIGHT:g})")
