"""Running a plan: skip the runs already in results.csv with status ok, hand the rest to a
backend, record each row as it arrives, and finish with results.csv compacted,
results.parquet (when pyarrow is importable) and summary.md with its plots — also when
the sweep is interrupted, so that what finished is never lost."""

from __future__ import annotations

import time
from contextlib import closing
from dataclasses import dataclass
from pathlib import Path

from paddysim.sweep.plan import SweepPlan
from paddysim.sweep.progress import SweepProgress
from paddysim.sweep.results import ResultsTable
from paddysim.sweep.summary import write_summary


@dataclass
class SweepOutcome:
    """What one invocation did. ``failed``: runs of this invocation that failed."""

    total: int
    skipped: int
    ok: int
    failed: int
    wall_s: float
    csv: Path
    parquet: Path | None
    summary: Path | None

    @property
    def exit_code(self) -> int:
        """0 when every run finished ok (now or before), 1 when some failed."""
        return 1 if self.failed else 0


def run_sweep(plan: SweepPlan, backend, progress: bool | None = None) -> SweepOutcome:
    """Run what ``plan`` has left to run on ``backend`` (see :mod:`.backends`)."""
    t0 = time.perf_counter()
    table = ResultsTable(plan.out_dir, plan.setting_keys)
    finished = table.finished_ok()
    todo = [s for s in plan.specs if s.key not in finished]
    bar = SweepProgress(len(todo), len(plan.specs) - len(todo), progress)
    parquet = summary = None
    try:
        if todo:
            with closing(backend.run(todo)) as rows:
                for row in rows:
                    table.add(row)
                    bar.update(row)
    finally:
        bar.close()
        table.reorder(s.key for s in plan.specs)
        parquet = table.close()
        keys = {s.key for s in plan.specs}
        summary = write_summary(plan.out_dir, table.columns,
                                [r for k, r in table.rows.items() if k in keys])
    return SweepOutcome(total=len(plan.specs), skipped=len(plan.specs) - len(todo),
                        ok=bar.completed, failed=bar.failed,
                        wall_s=time.perf_counter() - t0, csv=table.csv_path,
                        parquet=parquet, summary=summary)
