"""Detector weights files: one ``torch.save`` of plain tensors, lists and dicts.

Layout (all fields required unless noted)::

    {"format": "perception.detector.weights", "version": 1,
     "config": DetectorConfig.to_dict(), "class_names": [str, ...],
     "anchors": float tensor (S, 3, 2) px at input_size, "input_size": int (width),
     "input_height": int (optional; absent: square, = input_size),
     "state_dict": {name: tensor}, "meta": {str: str | int | float}  (optional)}

A training checkpoint (``last.pt``, see train.py) is accepted wherever a weights file is: its
``model`` field is one. Files load with ``torch.load(weights_only=True)``: no pickled code ever runs. Every problem
(missing, truncated, not a weights file, another config) is an :class:`InputError` that
names the file and the field.
"""

from __future__ import annotations

import os
from pathlib import Path

import torch

from perception.detector.configs import DetectorConfig
from perception.detector.model import YOLOv3
from perception.errors import InputError
from perception.fileio import atomic_path

FORMAT = "perception.detector.weights"
CHECKPOINT_FORMAT = "perception.detector.checkpoint"
VERSION = 1


def atomic_torch_save(obj: object, path: str | os.PathLike) -> None:
    """``torch.save`` to a temporary file beside ``path``, then rename (never half-written)."""
    with atomic_path(path) as tmp:
        torch.save(obj, tmp)


def weights_dict(model: YOLOv3, class_names: list[str] | tuple[str, ...], meta: dict | None = None) -> dict:
    """The plain dict that :func:`save_weights` writes."""
    if getattr(model, "fused", False):
        raise ValueError("a fused model cannot be saved as weights (BatchNorm folded away)")
    return {
        "format": FORMAT,
        "version": VERSION,
        "config": model.config.to_dict(),
        "class_names": list(class_names),
        "anchors": model.anchors.detach().cpu().clone(),
        "input_size": int(model.input_size),
        "input_height": int(model.input_height),
        "state_dict": {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
        "meta": dict(meta or {}),
    }


def save_weights(
    model: YOLOv3, path: str | os.PathLike, class_names: list[str] | tuple[str, ...],
    meta: dict | None = None,
) -> None:
    """Write a weights file atomically."""
    atomic_torch_save(weights_dict(model, class_names, meta), path)


def read_weights_file(path: str | os.PathLike) -> dict:
    """Load and check the top-level fields of a weights file (no model built yet)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: weights file not found (no such file).")
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # truncated zip, foreign pickle, not a torch file at all ...
        reason = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        if "weights only load failed" in reason.lower():  # torch's advice would disable safety
            reason = "it holds objects other than plain tensors, lists and dicts; refused, " \
                     "nothing in it was run"
        raise InputError(
            f"{path}: could not read this as a detector weights file; it may be truncated or "
            f"not a torch file ({reason[:200]})."
        ) from None
    if isinstance(data, dict) and data.get("format") == CHECKPOINT_FORMAT and isinstance(data.get("model"), dict):
        data = data["model"]  # a training checkpoint (last.pt) holds a weights dict
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise InputError(
            f"{path}: not a perception detector weights file (field 'format' should be "
            f"{FORMAT!r}); train one with `perception train` or pass another --weights."
        )
    for key, kind in (("config", dict), ("class_names", list), ("anchors", torch.Tensor),
                      ("input_size", int), ("state_dict", dict)):
        if not isinstance(data.get(key), kind):
            raise InputError(f"{path}: field {key!r} is missing or not a {kind.__name__}.")
    if "input_height" in data and not isinstance(data["input_height"], int):
        raise InputError(f"{path}: field 'input_height' is not an int.")
    for key in ("input_size", "input_height"):
        side = data.get(key, 32)
        if isinstance(side, bool) or not 32 <= side <= 8192 or side % 32:
            raise InputError(f"{path}: field {key!r} is {side!r}; expected a multiple of 32 "
                             "from 32 to 8192 px.")
    if not all(isinstance(n, str) for n in data["class_names"]):
        raise InputError(f"{path}: field 'class_names' must list strings.")
    anchors = data["anchors"]
    if not anchors.is_floating_point() or anchors.ndim != 3 or anchors.shape[1:] != (3, 2) \
            or not bool(torch.isfinite(anchors).all()) or not bool((anchors > 0).all()):
        raise InputError(f"{path}: field 'anchors' is a {anchors.dtype} tensor of shape "
                         f"{tuple(anchors.shape)}; expected positive finite floats (S, 3, 2).")
    bad = [k for k, v in data["state_dict"].items()
           if not isinstance(k, str) or not isinstance(v, torch.Tensor)]
    if bad:
        raise InputError(f"{path}: field 'state_dict' entry {bad[0]!r:.60} is not a named "
                         "tensor.")
    if data.get("version") != VERSION:
        raise InputError(f"{path}: field 'version' is {data.get('version')!r}; this code reads {VERSION}.")
    return data


def load_weights(
    path: str | os.PathLike, expected_config: str | None = None
) -> tuple[YOLOv3, dict]:
    """Build the network a weights file describes and load its tensors.

    Args:
        path: the weights file.
        expected_config: when given, the file's config name must equal it.

    Returns:
        ``(model in eval mode, the file's dict without state_dict)``.
    """
    data = read_weights_file(path)
    cfg = DetectorConfig.from_dict(data["config"], source=f"{path}: field 'config'")
    if expected_config is not None and cfg.name != expected_config:
        raise InputError(
            f"{path}: field 'config.name' is {cfg.name!r}, but {expected_config!r} was asked for; "
            "pick the weights trained for that config or drop the config option."
        )
    if len(data["class_names"]) != cfg.num_classes:
        raise InputError(
            f"{path}: field 'class_names' lists {len(data['class_names'])} names for a "
            f"{cfg.num_classes}-class config."
        )
    try:
        model = YOLOv3(cfg, data["anchors"], data["input_size"], data.get("input_height"))
        model.load_state_dict(data["state_dict"], strict=True)
    except (RuntimeError, ValueError) as err:
        first = str(err).strip().splitlines()[0][:200]
        raise InputError(
            f"{path}: field 'state_dict' does not fit config {cfg.name!r} (the tensors belong to "
            f"another network: {first})."
        ) from None
    model.eval()
    info = {k: v for k, v in data.items() if k != "state_dict"}
    return model, info
