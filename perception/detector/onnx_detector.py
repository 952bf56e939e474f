"""``--detector onnx:FILE.onnx``: a YOLO-style ONNX model run by onnxruntime on the CPU.

The layout it takes (what ``perception export onnx`` writes; see docs/plugins.md):

- one input, ``(B, 3, H, W)`` float32 RGB in [0, 1], letterboxed to ``W × H`` (grey 114
  padding, see letterbox.py); the size is the input's static shape or the metadata entry
  ``input_size`` (``416`` or ``512x384``), each side a multiple of 32;
- one output (the first, if several), ``(B, N, 5 + C)`` float32 rows ``x1, y1, x2, y2,
  objectness, p_0 … p_{C-1}`` in input pixels, C ≥ 1 (class 0 person, 1 water_buffalo).

Score thresholding, class-aware NMS and the mapping back to image pixels are the built-in
detector's (:func:`perception.detector.postprocess.postprocess`), so an exported model gives
the same boxes. Any other layout is refused when the model loads, with an InputError
naming the file and what does not fit.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from perception.detector.input_size import parse_input_size
from perception.detector.letterbox import letterbox, to_tensor_batch
from perception.detector.nms import check_box_merge
from perception.detector.postprocess import postprocess
from perception.errors import InputError
from perception.onnx_session import open_session

LAYOUT = ("input (B, 3, H, W) float32 RGB in [0, 1], letterboxed; output (B, N, 5 + C) rows "
          "x1, y1, x2, y2, objectness, class probabilities in input pixels")


class OnnxDetector:
    """``detect(image (H, W, 3) uint8 RGB) -> (N, 6) float32`` x1, y1, x2, y2, score, class.

    Args:
        path: the ``.onnx`` file.
        conf_threshold: minimum score kept (0–1).
        nms_iou: IoU above which a lower-scoring box of the same class is dropped.
        threads: onnxruntime intra-op threads.
        max_detections: cap on boxes per image.
        box_merge: IoU above which a kept box averages its cluster (0 = plain NMS).
    """

    def __init__(self, path: str | os.PathLike, conf_threshold: float = 0.25,
                 nms_iou: float = 0.45, threads: int = 1, max_detections: int = 300,
                 box_merge: float = 0.0) -> None:
        self.path = Path(path)
        self.box_merge = check_box_merge(box_merge)
        self.conf_threshold, self.nms_iou = float(conf_threshold), float(nms_iou)
        self.max_detections = int(max_detections)
        self._session = _open(self.path, int(threads))
        meta = self._session.get_modelmeta().custom_metadata_map
        inputs, outputs = self._session.get_inputs(), self._session.get_outputs()
        if len(inputs) != 1:
            self._refuse(f"it has {len(inputs)} inputs, not one")
        shape = list(inputs[0].shape)
        if len(shape) != 4 or shape[1] != 3 or "float" not in inputs[0].type:
            self._refuse(f"its input {inputs[0].name!r} is {inputs[0].type} {shape}, not a float "
                         "tensor (B, 3, H, W)")
        self.input_size, self.input_height = _input_size(shape, meta, self)
        self._input = inputs[0].name
        self._output = outputs[0].name
        try:
            probe = self._run(np.zeros((1, 3, self.input_height, self.input_size), np.float32))
        except Exception as err:  # noqa: BLE001 - onnxruntime raises its own types
            first = str(err).strip().splitlines()[0][:200] if str(err).strip() else \
                type(err).__name__
            self._refuse(f"it fails on one blank image ({first})")
        if probe.ndim != 3 or probe.shape[0] != 1 or probe.shape[2] < 6:
            self._refuse(f"its output {self._output!r} has shape {list(probe.shape)} for one "
                         "image; expected (1, N, 5 + C) with C >= 1")
        self.num_classes = probe.shape[2] - 5
        self.config_name = meta.get("config", self.path.stem)
        self.metadata = dict(meta)
        self.precision = meta.get("precision", "fp32")  # int8: perception.detector.quantize
        self.class_names = _class_names(meta, self.num_classes)

    def _refuse(self, why: str) -> None:
        raise InputError(f"detector.kind onnx:{self.path}: {why}. The ONNX detector takes {LAYOUT} "
                         "(what `perception export onnx` writes; see docs/plugins.md).")

    def _run(self, batch: np.ndarray) -> np.ndarray:
        return np.asarray(self._session.run([self._output], {self._input: batch})[0])

    def detect(self, image: np.ndarray) -> np.ndarray:
        """Detect in one RGB uint8 ``(H, W, 3)`` image; ``(N, 6)`` float32."""
        boxed, info = letterbox(np.asarray(image), (self.input_size, self.input_height))
        pred = self._run(to_tensor_batch([boxed]))[0].astype(np.float32, copy=False)
        return postprocess(pred, info, self.conf_threshold, self.nms_iou, self.max_detections,
                           self.box_merge)


def _class_names(meta: dict, count: int) -> tuple[str, ...]:
    """The metadata's class names when they fit the output, else ``class_0`` …"""
    try:
        names = json.loads(meta.get("class_names", "null"))
    except ValueError:
        names = None
    if isinstance(names, list) and len(names) == count and all(isinstance(n, str) for n in names):
        return tuple(names)
    return tuple(f"class_{i}" for i in range(count))


def _open(path: Path, threads: int):
    return open_session(
        path, threads, f"detector.kind onnx:{path}",
        missing_runtime=f"detector.kind onnx:{path}: needs onnxruntime, which is not "
                        "installed: pip install 'paddysim[onnx]' (or onnxruntime)",
        missing_file=f"detector.kind onnx:{path}: no such file")


def _input_size(shape: list, meta: dict, det: OnnxDetector) -> tuple[int, int]:
    """The input ``(width, height)``: the static shape's, else the metadata's."""
    h, w = shape[2], shape[3]
    if not (isinstance(h, int) and isinstance(w, int)):
        try:
            w, h = parse_input_size(meta.get("input_size", ""), "input_size")
        except InputError:
            det._refuse("its input size is dynamic and the metadata has no valid 'input_size' "
                        "(a side or WIDTHxHEIGHT)")
    if h <= 0 or w <= 0 or h % 32 or w % 32:
        det._refuse(f"its input is {w}x{h} (width x height); each side must be a multiple "
                    "of 32")
    return int(w), int(h)
