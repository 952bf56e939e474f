"""The lab beside the product: the steps that remake the shipped models (``make models``),
the probes and A/B rows measured beside them, and the card writers. Not installed: run it
from the repository root (``python -m experiments.models``, ``python -m experiments.lab``).
"""
