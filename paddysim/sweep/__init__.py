"""Sweeps: many scenarios × seeds × settings as independent closed-loop runs, one row each
in results.csv, aggregated in summary.md — on a local process pool or on Ray.

- :mod:`.grid` parses ``--seeds`` / ``--set`` and expands the grid (stable run keys);
- :mod:`.plan` checks the inputs and builds the run specs;
- :mod:`.worker` runs one spec and returns its row (never raises);
- :mod:`.backends` runs specs locally (fresh process per run) or as Ray tasks;
- :mod:`.results` appends rows to results.csv (and Parquet);
- :mod:`.summary` writes summary.md and plots; :mod:`.progress` the progress bar;
- :mod:`.execute` ties them together, resuming from results.csv.
"""

from paddysim.sweep.backends import LocalBackend, RayBackend, make_backend
from paddysim.sweep.execute import SweepOutcome, run_sweep
from paddysim.sweep.grid import RunSpec, parse_seeds, parse_settings
from paddysim.sweep.plan import SweepPlan, make_plan

__all__ = ["LocalBackend", "RayBackend", "RunSpec", "SweepOutcome", "SweepPlan",
           "make_backend", "make_plan", "parse_seeds", "parse_settings", "run_sweep"]
