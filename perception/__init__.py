"""The paper's perception stack: an improved two-scale YOLOv3 and deep SORT.

Usable with no simulator at all (real footage, MOTChallenge files). This package never
imports :mod:`paddysim`.
"""

CLASS_NAMES: tuple[str, ...] = ("person", "water_buffalo")

__all__ = ["CLASS_NAMES"]
