"""Detector defaults that parsers show in their help, in a leaf module (no numpy, no torch)
that both the parsers and the detector code import."""

from __future__ import annotations

# The IoU above which the closed loop and `perception evaluate` merge an NMS cluster
# (merge_clusters); 0 turns merging off.
BOX_MERGE = 0.6
