"""``python -m paddysim.hazard.benchmark_worker``: one benchmark episode in a fresh
process — its spec as JSON on stdin, its row as JSON on stdout (what the libraries print
goes to stderr), as the sweep's worker does for a run."""

from __future__ import annotations

import json
import os
import sys


def main() -> int:
    result = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(2, 1)  # whatever the libraries print (also from C) goes to stderr
    sys.stdout = sys.stderr
    from paddysim.hazard.benchmark_episode import run_episode_spec

    row = run_episode_spec(json.loads(sys.stdin.read()))
    result.write(json.dumps(row, default=str) + "\n")
    result.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
