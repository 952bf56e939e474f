"""Static int8 quantization of an exported detector, calibrated on images of its domain.

``perception export onnx --weights W.pt --out W-int8.onnx --int8 --calibrate DATA`` writes
an ONNX model whose network (the nodes under ``/model/``) runs in int8 with onnxruntime:
weights per output channel (signed), activations per tensor (unsigned), ranges from the
min/max over the calibration images (QDQ format, which onnxruntime's CPU provider fuses
into integer convolutions). The decode after the network (sigmoid, exp, the anchor
arithmetic) stays float: quantizing it loses the scores.

The file records what it was made from (metadata ``precision`` int8,
``source_sha256`` of the weights file, ``calibration`` images and folders), so that
``detector.precision int8`` can refuse an int8 file that belongs to other weights.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from perception.detector.input_size import parse_input_size
from perception.detector.letterbox import letterbox, to_tensor_batch
from perception.errors import InputError
from perception.fileio import atomic_path, file_sha256

NETWORK_PREFIX = "/model/"  # torch.onnx names the wrapped network's nodes so (export.py)


def int8_path(weights: str | os.PathLike) -> Path:
    """Where the int8 model of a weights file lives: ``NAME-int8.onnx`` beside it."""
    weights = Path(weights)
    return weights.with_name(f"{weights.stem}-int8.onnx")


def calibration_batches(data_dirs: list[str], count: int, size: tuple[int, int]
                        ) -> Iterator[np.ndarray]:
    """``(1, 3, H, W)`` float32 letterboxed inputs of the first ``count`` images of the
    datasets (in their listed order, so that a calibration is repeatable)."""
    from perception.detector.datasets import load_sample, read_datasets

    spec = read_datasets(data_dirs[0] if len(data_dirs) == 1 else data_dirs)
    samples = list(spec.samples)[:count]
    if not samples:
        raise InputError(f"--calibrate {', '.join(data_dirs)}: the dataset has no images")
    for sample in samples:
        image, _ = load_sample(sample, spec.names)
        boxed, _ = letterbox(image, size)
        yield to_tensor_batch([boxed])


def quantize_int8(weights: str | os.PathLike, out: str | os.PathLike, data_dirs: list[str],
                  images: int = 64, img_size=None) -> Path:
    """Export ``weights`` to ONNX and write its int8 model to ``out``; returns ``out``.

    Two ends of the network stay float, each measured on held-out images: the stem (its
    3-channel convolution on the image; int8 there cost 0.007 strict mIoU) and the heads'
    last convolutions (the raw box and score logits). Percentile ranges instead of
    min/max did no better."""
    try:
        import onnx
        from onnxruntime.quantization import (
            CalibrationDataReader,
            CalibrationMethod,
            QuantFormat,
            QuantType,
            quantize_static,
        )
        from onnxruntime.quantization.shape_inference import quant_pre_process
    except ImportError:
        raise InputError("int8 quantization needs the optional packages: pip install onnx "
                         "onnxruntime.") from None
    from perception.detector.export import export_onnx

    if images < 1:
        raise InputError(f"--calibration-images: {images} is not a positive number of images")
    out = Path(out)
    with tempfile.TemporaryDirectory(prefix="perception-int8-") as tmp:
        fp32, prepared = Path(tmp) / "fp32.onnx", Path(tmp) / "prepared.onnx"
        export_onnx(weights, fp32, img_size=img_size)
        meta = {p.key: p.value for p in onnx.load(str(fp32)).metadata_props}
        width, height = parse_input_size(meta["input_size"], "input_size")
        quant_pre_process(str(fp32), str(prepared), skip_symbolic_shape=True)
        graph = onnx.load(str(prepared)).graph
        network = [n for n in graph.node if n.name.startswith(NETWORK_PREFIX)]
        network = [n.name for n in network if n.name not in _float_ends(graph)]
        batches = calibration_batches(list(data_dirs), images, (width, height))

        class _Reader(CalibrationDataReader):
            def get_next(self) -> dict | None:
                batch = next(batches, None)
                return None if batch is None else {"images": batch}

        with atomic_path(out) as tmp_out:
            quantize_static(str(prepared), str(tmp_out), _Reader(), quant_format=QuantFormat.QDQ,
                            per_channel=True, activation_type=QuantType.QUInt8,
                            weight_type=QuantType.QInt8, calibrate_method=CalibrationMethod.MinMax,
                            nodes_to_quantize=network)
            proto = onnx.load(str(tmp_out))
            del proto.metadata_props[:]
            meta.update(precision="int8", source_sha256=file_sha256(weights),
                        calibration=json.dumps({"images": images, "method": "minmax",
                                                "data": [str(d) for d in data_dirs]}))
            for key, value in sorted(meta.items()):
                entry = proto.metadata_props.add()
                entry.key, entry.value = key, value
            onnx.save(proto, str(tmp_out))
    return out


def _float_ends(graph) -> set[str]:
    """Names of the network nodes that stay float: the stem (the nodes from the graph input
    to the first activation) and the nodes whose outputs the decode reads."""
    network = [n for n in graph.node if n.name.startswith(NETWORK_PREFIX)]
    decode_inputs = {i for n in graph.node if not n.name.startswith(NETWORK_PREFIX)
                     for i in n.input}
    keep = {n.name for n in network if set(n.output) & decode_inputs}
    frontier = {i.name for i in graph.input}
    for node in network:  # topological order: walk the stem until its first activation
        if set(node.input) & frontier:
            keep.add(node.name)
            frontier |= set(node.output)
            if node.op_type not in ("Conv", "BatchNormalization"):
                break
    return keep


def check_source(path: Path, meta: dict, weights: Path, where: str) -> None:
    """Refuse an int8 file that is not made from ``weights`` (its ``source_sha256``)."""
    if meta.get("precision") != "int8":
        raise InputError(f"{where}: {path} is not an int8 model (its metadata has no "
                         "precision int8)")
    if meta.get("source_sha256") != file_sha256(weights):
        raise InputError(f"{where}: {path} was quantized from other weights than {weights}; "
                         f"remake it: perception export onnx --weights {weights} --out {path} "
                         "--int8 --calibrate DATA")
