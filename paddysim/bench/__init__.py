"""Benchmarks that print JSON (``paddysim bench KIND``): medians measured in one run."""
