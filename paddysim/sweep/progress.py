"""Progress of a sweep: completed / failed / remaining and an ETA — a tqdm bar when stderr
is a terminal, nothing otherwise (or with ``--quiet``)."""

from __future__ import annotations

import sys


class SweepProgress:
    """Call :meth:`update` with each finished row, :meth:`close` at the end."""

    def __init__(self, total: int, skipped: int = 0, enabled: bool | None = None) -> None:
        self.total, self.skipped = total, skipped
        self.completed = self.failed = 0
        enabled = sys.stderr.isatty() if enabled is None else enabled
        self.bar = None
        if enabled and total:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc="sweep", unit="run", dynamic_ncols=True,
                            smoothing=0.1)
            self._postfix()

    @property
    def remaining(self) -> int:
        return self.total - self.completed - self.failed

    def update(self, row: dict) -> None:
        if row.get("status") == "ok":
            self.completed += 1
        else:
            self.failed += 1
        if self.bar is not None:
            self._postfix(refresh=False)
            self.bar.update(1)

    def _postfix(self, refresh: bool = True) -> None:
        self.bar.set_postfix_str(f"completed {self.completed}, failed {self.failed}, "
                                 f"remaining {self.remaining}"
                                 + (f", skipped {self.skipped}" if self.skipped else ""),
                                 refresh=refresh)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
