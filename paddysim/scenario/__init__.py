"""Declarative scenario files: schema, loading, validation with file/line/field errors."""

from paddysim.scenario.loader import Scenario, available, load_scenario, resolve_path

__all__ = ["Scenario", "available", "load_scenario", "resolve_path"]
