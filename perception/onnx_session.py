"""Opening an ONNX file with onnxruntime's CPU provider: the one place both ONNX runtimes
of the stack (:mod:`perception.detector.onnx_detector`,
:mod:`perception.appearance.onnx_encoder`) open their models."""

from __future__ import annotations

from pathlib import Path

from perception.errors import InputError


def open_session(path: Path, threads: int, label: str, missing_runtime: str,
                 missing_file: str):
    """An ``onnxruntime.InferenceSession`` on the CPU with ``threads`` intra-op threads and
    no busy-waiting between calls (the simulator and the tracker share these cores).
    Every failure is an InputError: ``missing_runtime`` without onnxruntime,
    ``missing_file`` without the file, ``label: not a model onnxruntime can load (why)``
    for a file it refuses."""
    try:
        import onnxruntime as ort
    except ImportError:
        raise InputError(missing_runtime) from None
    if not path.is_file():
        raise InputError(missing_file)
    options = ort.SessionOptions()
    options.intra_op_num_threads = max(1, threads)
    options.inter_op_num_threads = 1
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    options.add_session_config_entry("session.intra_op.allow_spinning", "0")
    options.log_severity_level = 3
    try:
        return ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
    except Exception as err:  # noqa: BLE001 - onnxruntime raises its own types
        first = str(err).strip().splitlines()[0][:300] if str(err).strip() else type(err).__name__
        raise InputError(f"{label}: not a model onnxruntime can load ({first})") from None
