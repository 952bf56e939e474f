"""The scoring defaults that both command lines show in their help: which ground truth is
"don't care" (see :mod:`perception.metrics.score`). A leaf module (no numpy, no scipy), so
that building a parser does not import the metrics."""

from __future__ import annotations

MIN_VISIBILITY = 0.25  # GT visible below this fraction is don't-care (the default)
MIN_HEIGHT = 10.0  # px: GT lower than this is don't-care (the default)
