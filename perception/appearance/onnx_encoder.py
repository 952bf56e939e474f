"""``encoder.runtime onnxruntime``: the appearance CNN exported to ONNX and run by onnxruntime.

The exported graph takes ``crops`` ``(B, H, W, 3)`` uint8 RGB at the network input
(128 × 64 px for the shipped weights; any batch size) and returns ``descriptors``
``(B, dim)`` float32 unit vectors: the scaling to [0, 1], the mean / std normalisation and
the channel reordering are inside the graph, so one ``run`` per frame does all of the
work after the crops are cut. The crops are cut and resized exactly as
:class:`~perception.appearance.encoder.AppearanceEncoder` cuts them, so the descriptors
agree with torch's to about 1e-7 (cosine). One intra-op thread by default, every graph
optimisation on, no busy-waiting between frames (the simulator and the detector share
the cores). Needs the optional ``onnx`` extra (``pip install 'paddysim[onnx]'``).
"""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from perception.appearance.crops import resize_crops
from perception.errors import InputError
from perception.fileio import atomic_path
from perception.onnx_session import open_session

if TYPE_CHECKING:
    from perception.appearance.encoder import AppearanceEncoder

INPUT_NAME, OUTPUT_NAME = "crops", "descriptors"


def export_encoder_onnx(encoder: AppearanceEncoder, out: str | os.PathLike,
                        opset: int = 17) -> Path:
    """Write ``encoder``'s network, preprocessing included, as an ONNX file with a dynamic
    batch (its configuration in the metadata entry ``config``); returns the path."""
    try:
        import onnx
    except ImportError:
        raise InputError("encoder.runtime onnxruntime: the export needs the optional "
                         "packages: pip install 'paddysim[onnx]' (onnx, onnxruntime).") from None
    h, w = (int(v) for v in encoder.config["input_hw"])
    import torch

    graph = _preprocessed(encoder).eval()
    out = Path(out)
    with atomic_path(out) as tmp_path:
        tmp = str(tmp_path)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            torch.onnx.export(graph, (torch.zeros(1, h, w, 3, dtype=torch.uint8),), tmp,
                              input_names=[INPUT_NAME], output_names=[OUTPUT_NAME],
                              opset_version=opset,
                              dynamic_axes={INPUT_NAME: {0: "batch"}, OUTPUT_NAME: {0: "batch"}},
                              dynamo=False)
        proto = onnx.load(tmp)
        entry = proto.metadata_props.add()
        entry.key, entry.value = "config", json.dumps(encoder.config, sort_keys=True)
        onnx.save(proto, tmp)
    return out


def _preprocessed(encoder: AppearanceEncoder):
    """The torch module uint8 ``(B, H, W, 3)`` → the network's normalised
    ``(B, 3, H, W)`` → descriptors (torch loads here, only for an export)."""
    from torch import nn

    class Preprocessed(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.net = encoder.net
            self.register_buffer("mean", encoder._mean.clone())
            self.register_buffer("std", encoder._std.clone())

        def forward(self, crops):
            x = crops.permute(0, 3, 1, 2).float() / 255.0
            return self.net((x - self.mean) / self.std)

    return Preprocessed()


class OnnxAppearanceEncoder:
    """``(image, boxes) -> (N, dim)`` unit descriptors, as
    :class:`~perception.appearance.encoder.AppearanceEncoder`, run by onnxruntime.

    Args:
        path: an ``.onnx`` file written by :func:`export_encoder_onnx` (onnxruntime reads
            it whole when the session opens; the file may go afterwards).
        threads: onnxruntime intra-op threads (≥ 1).
    """

    def __init__(self, path: str | os.PathLike, threads: int = 1) -> None:
        self.path = Path(path)
        self._session = _open(self.path, int(threads))
        meta = self._session.get_modelmeta().custom_metadata_map
        try:
            self.config = json.loads(meta["config"])
            h, w = (int(v) for v in self.config["input_hw"])
            dim = int(self.config["dim"])
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{self.path}: not an appearance encoder exported by "
                             "export_encoder_onnx (metadata entry 'config' with input_hw "
                             "and dim missing or unreadable).") from None
        self.input_hw, self._dim = (h, w), dim
        self._buffer = np.zeros((0, h, w, 3), dtype=np.uint8)

    @property
    def dim(self) -> int:
        return self._dim

    def embed(self, crops: np.ndarray) -> np.ndarray:
        """``(B, dim)`` float32 descriptors of resized crops ``(B, H, W, 3)`` uint8."""
        if len(crops) == 0:
            return np.zeros((0, self.dim), dtype=np.float32)
        out = self._session.run([OUTPUT_NAME], {INPUT_NAME: np.ascontiguousarray(crops)})[0]
        return np.asarray(out, dtype=np.float32)

    def __call__(self, image_rgb: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        """``(N, dim)`` float32 unit descriptors of ``boxes`` (N, 4) x1, y1, x2, y2 px in
        ``image_rgb`` (H, W, 3) uint8, all crops in one ``run``."""
        image = np.asarray(image_rgb)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ValueError(f"image must be HxWx3 uint8, got {image.shape} {image.dtype}")
        boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
        if len(self._buffer) < len(boxes):  # grown, never shrunk: one allocation per size
            self._buffer = np.zeros((len(boxes), *self.input_hw, 3), dtype=np.uint8)
        crops = resize_crops(image, boxes, self.input_hw, out=self._buffer[:len(boxes)])
        return self.embed(crops)


def _open(path: Path, threads: int):
    return open_session(
        path, threads, str(path),
        missing_runtime="encoder.runtime onnxruntime: onnxruntime is not installed: pip "
                        "install 'paddysim[onnx]' (or onnxruntime), or use encoder.runtime "
                        "torch.",
        missing_file=f"{path}: no such ONNX appearance-encoder file.")
