"""Flags several ``paddysim`` sub-commands share: the perception choice (``--detector``,
``--weights``, ``--tracker``, ``--encoder``, ``--set``) and how they become a settings
dict. Positive numbers and the scoring flags come from :mod:`perception.clitools`."""

from __future__ import annotations

import argparse

from perception.clitools import add_scoring_arguments, positive

__all__ = ["add_perception_arguments", "add_scoring_arguments", "config_from_flags",
           "positive"]


def add_perception_arguments(p: argparse.ArgumentParser) -> None:
    """The perception flags of ``run`` and ``suite`` (validated when the stack is built)."""
    p.add_argument("--detector", default="yolo", metavar="KIND",
                   help="yolo (trained weights), oracle (ground truth + configured noise), "
                        "onnx:FILE.onnx or python:MODULE_OR_FILE.py:FACTORY")
    p.add_argument("--weights", default=None, help="detector weights (default: shipped)")
    p.add_argument("--tracker", default="deepsort", metavar="KIND",
                   help="deepsort (the reference, default), sort, bytetrack, strongsort, none "
                        "or python:MODULE_OR_FILE.py:FACTORY")
    p.add_argument("--encoder", default="auto", metavar="KIND",
                   help="appearance descriptor for the tracker: auto (shipped CNN if present), "
                        "cnn, histogram, constant or python:MODULE_OR_FILE.py:FACTORY")
    p.add_argument("--set", dest="settings", action="append", default=[], metavar="KEY=VALUE",
                   help="perception setting, e.g. oracle.box_noise=0.05 or tracker.max_age=15")


def config_from_flags(args: argparse.Namespace) -> dict:
    """The perception settings from the flags (see :func:`paddysim.loop.pipeline.default_config`);
    ``--set`` is applied last. Every value is checked against the settings schema here,
    before any work starts (InputError naming the flag or key)."""
    from paddysim.loop import pipeline
    from paddysim.util.settings import apply_settings
    from perception.settings import check_dotted

    config = pipeline.default_config()
    for flag, group, key in (("--detector", "detector", "kind"), ("--weights", "detector",
                             "weights"), ("--tracker", "tracker", "kind"),
                             ("--encoder", "encoder", "kind")):
        config[group][key] = getattr(args, flag[2:])
        if key != "kind" or not any(s.startswith(f"{group}.kind=") for s in args.settings):
            check_dotted(pipeline.SCHEMA, config, f"{group}.{key}", flag)
    config = apply_settings(config, args.settings, schema=pipeline.SCHEMA)
    pipeline.merge_config(config, where="the perception settings")
    return config
