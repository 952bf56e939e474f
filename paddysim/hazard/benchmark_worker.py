"""``python -m paddysim.hazard.benchmark_worker``: benchmark episodes in a worker process.

Each line on stdin is one episode's spec as JSON; each answer is that episode's row as one
JSON line on stdout, written as soon as the episode ends, until stdin closes. What the
libraries print (also from C) goes to stderr, so stdout carries rows only. One process
runs many episodes (:class:`~paddysim.hazard.benchmark_backends.ProcessBackend` replaces
it now and then): the process start and the imports are paid once, not per episode. Every
episode builds its own env, world and perception stack from its spec, so a row does not
depend on what ran before it in the process. The worker keeps its emptied EGL session
between episodes (``PADDYSIM_REUSE_EGL=1``, :mod:`paddysim.world.bullet`): rows equal to
fresh sessions' over the whole v1 suite.
"""

from __future__ import annotations

import json
import os
import sys


def main() -> int:
    result = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(2, 1)  # whatever the libraries print (also from C) goes to stderr
    sys.stdout = sys.stderr
    from paddysim.world.bullet import REUSE_ENV

    os.environ.setdefault(REUSE_ENV, "1")
    from paddysim.hazard.benchmark_episode import run_episode_spec

    for line in sys.stdin:
        if not line.strip():
            continue
        row = run_episode_spec(json.loads(line))
        result.write(json.dumps(row, default=str) + "\n")
        result.flush()
    result.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
