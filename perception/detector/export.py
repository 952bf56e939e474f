"""ONNX export (needs the optional ``onnx`` extra: ``pip install 'paddysim[onnx]'``).

The exported graph takes ``images`` ``(B, 3, S, S)`` float32 RGB in [0, 1] (letterboxed,
see letterbox.py) and returns ``predictions`` ``(B, N, 5 + C)`` rows
``x1, y1, x2, y2, objectness, p_0 … p_{C-1}`` in input pixels — the same as
:meth:`Detector.raw`; thresholding and NMS stay outside the graph. The config name, class
names, anchors and input size are stored as ONNX metadata.
"""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path

import torch
from torch import nn

from perception.detector.decode import decode
from perception.detector.input_size import parse_input_size, size_text
from perception.detector.model import YOLOv3
from perception.detector.weights import load_weights
from perception.errors import InputError
from perception.fileio import atomic_path


class _Decoded(nn.Module):
    """Network + decode for a fixed input size, as one traceable module."""

    def __init__(self, model: YOLOv3) -> None:
        super().__init__()
        self.model = model
        self.register_buffer("anchors", model.anchors.detach().clone())

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return decode(self.model(images), self.anchors, self.model.strides, self.model.num_classes,
                      self.model.config.xy_scale)


def export_onnx(weights: str | os.PathLike, out: str | os.PathLike,
                img_size: int | str | tuple[int, int] | None = None, opset: int = 17) -> Path:
    """Write an ONNX model for a weights file (at ``img_size``: a side, ``"WxH"`` or
    ``(W, H)``; default the weights' own input); returns the output path."""
    try:
        import onnx
    except ImportError:
        raise InputError("ONNX export needs the optional packages: pip install onnx onnxruntime.") from None
    model, info = load_weights(weights)
    width, height = parse_input_size(img_size if img_size is not None else model.input_wh)
    wrapper = _Decoded(model.eval()).eval()
    out = Path(out)
    with atomic_path(out) as tmp_path:
        tmp = str(tmp_path)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            torch.onnx.export(
                wrapper, (torch.zeros(1, 3, height, width),), tmp, input_names=["images"],
                output_names=["predictions"], opset_version=opset,
                dynamic_axes={"images": {0: "batch"}, "predictions": {0: "batch"}}, dynamo=False,
            )
        proto = onnx.load(tmp)
        meta = {"config": model.config.name, "class_names": json.dumps(info["class_names"]),
                "anchors": json.dumps(model.anchors.tolist()),
                "input_size": size_text(width, height)}
        for key, value in meta.items():
            entry = proto.metadata_props.add()
            entry.key, entry.value = key, value
        onnx.save(proto, tmp)
    return out
