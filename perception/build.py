"""The one builder of the perception stack, from a settings dict (``perception
track-video`` and the simulator's pipeline both use it).

Settings (``default_config()``; ``paddysim`` adds its ``oracle`` group):

- ``detector.kind``: ``yolo`` (``detector.weights``, default the shipped lite model),
  ``onnx:FILE.onnx`` (onnxruntime on the CPU) or ``python:MODULE_OR_FILE.py:FACTORY``;
- ``detector.runtime`` (``yolo`` only): ``auto`` (default: onnxruntime where it is
  installed and the network runs on the CPU in fp32 or int8, else torch), ``torch``, or
  ``onnxruntime``: the weights are exported to ONNX when the stack is built (once per
  weights file, kept in :mod:`perception.onnx_cache`) and run by onnxruntime: the same
  boxes (det.txt's two decimals), about 1.5× faster on one core (the overlapped loop's);
- ``detector.precision``: ``auto`` (default: int8 where onnxruntime runs the network and
  the weights have their own ``NAME-int8.onnx`` at the input asked, else fp32), ``fp32``;
  ``bf16`` (torch); ``int8`` (onnxruntime, the weights' ``NAME-int8.onnx``:
  :mod:`perception.detector.quantize`);
- ``detector.device`` (``yolo``, torch runtime): ``cpu`` (default) or ``cuda``;
- ``detector.input_size`` (``yolo`` only): the network input, ``null`` (the weights' own),
  a side (``416``) or ``WIDTHxHEIGHT`` (``640x480``: a camera frame at full resolution);
- ``encoder.kind``: ``auto`` (the shipped CNN if present, else the colour histogram),
  ``cnn``, ``histogram``, ``constant`` (no appearance) or ``python:…:FACTORY`` (an object
  with ``encode(image, boxes (N, 4)) -> (N, D)``);
- ``encoder.runtime`` (the CNN only): ``auto`` (default, as the detector's), ``torch``, or
  ``onnxruntime`` (exported to ONNX when the stack is built, like ``detector.runtime``);
- ``tracker.kind``: whatever :func:`perception.tracking.registry.build_tracker` knows.

Each group also has ``options``, a free mapping for a plug-in's own settings
(``--set detector.options.min_height=20``); a plug-in's factory gets its whole group.

Every group is declared once in the settings schema (:mod:`perception.settings.groups`;
``paddysim settings`` prints it): ``default_config()`` and ``merge_config()`` are views of
it, and a bad key or value is an :class:`~perception.errors.InputError` naming the key.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from perception import assets
from perception.detector.input_size import parse_input_size
from perception.detector.nms import BOX_MERGE, check_box_merge
from perception.errors import InputError
from perception.plugins import build_plugin, is_plugin, plugin_name
from perception.settings.core import Group, defaults, validate
from perception.settings.groups import PERCEPTION
from perception.stack import Describe, Detect, PerceptionStack
from perception.tracking.registry import build_tracker, uses_appearance

ONNX_PREFIX = "onnx:"
RUNTIMES = ("torch", "onnxruntime", "auto")
T = TypeVar("T")
# Variant settings (perception.tracking.registry); None = the variant's own default (see
# the tracker group of perception.settings.groups)
VARIANT_SETTINGS = {k: None for k in ("lambda_motion", "high_confidence",
                                      "new_track_confidence", "ema_alpha", "nsa", "cascade")}


def default_config() -> dict:
    """Every perception setting with its default (the schema's
    :data:`~perception.settings.groups.PERCEPTION` groups)."""
    return defaults(PERCEPTION)


def merge_config(user: dict | None, base: dict | None = None, where: str = "config",
                 schema: Group = PERCEPTION, prefix: str = "") -> dict:
    """``base`` (default: the schema's defaults) updated with ``user``, every value checked
    against ``schema``: an unknown key, a wrong type, NaN or a value out of range is an
    InputError naming ``where`` and the key (dotted below ``prefix``)."""
    return validate(schema, user, where, base=base, prefix=prefix)


def set_dotted(config: dict, dotted: str, value) -> None:
    """``config['a']['b'] = value`` for ``dotted`` = 'a.b' (keys must exist, except below
    an ``options`` group, a plug-in's own settings, where any key may be added)."""
    keys = dotted.split(".")
    node = config
    for depth, k in enumerate(keys):
        free = "options" in keys[:depth]
        last = depth == len(keys) - 1
        if k not in node and not free:
            where = ".".join(keys[:depth])
            known = f" (known under {where}: {', '.join(node)})" if where else ""
            raise InputError(f"unknown setting {dotted!r}{known}")
        if last:
            node[k] = value
        else:
            if free and not isinstance(node.get(k), dict):
                node[k] = {}
            if not isinstance(node[k], dict):
                raise InputError(f"unknown setting {dotted!r}")
            node = node[k]


def detector_name(kind: str) -> str:
    """The detector's name in reports (``yolo``, ``onnx:lite.onnx``, ``pkg.mod:make``)."""
    if isinstance(kind, str) and kind.startswith(ONNX_PREFIX):
        return ONNX_PREFIX + Path(kind[len(ONNX_PREFIX):]).name
    return plugin_name(kind) if is_plugin(kind) else str(kind)


def _box_merge(cfg: dict) -> float:
    return check_box_merge(cfg.get("box_merge", BOX_MERGE), "detector.box_merge")


def build_detector(cfg: dict) -> Detect:
    """``detect(image) -> (N, 6)`` for the ``detector.*`` settings (not the oracle)."""
    kind = cfg["kind"]
    if kind == "yolo":
        weights = Path(cfg["weights"]) if cfg.get("weights") else assets.DETECTOR_WEIGHTS
        if not weights.is_file():
            raise InputError(f"{weights}: no detector weights there; give --weights FILE, "
                             "run `make models`, or use --detector oracle")
        precision, device = str(cfg.get("precision", "fp32")), str(cfg.get("device", "cpu"))
        runtime = detector_runtime(cfg.get("runtime", "torch"), precision, device)
        size = cfg.get("input_size")
        size = None if size is None else parse_input_size(size, "detector.input_size")
        precision = detector_precision(precision, runtime, weights, size)
        if runtime == "onnxruntime":
            if device != "cpu":
                raise InputError("detector.runtime onnxruntime: runs on the CPU only; "
                                 f"detector.device is {device!r}")
            return onnx_yolo(weights, cfg, precision, size).detect
        if precision == "int8":
            raise InputError("detector.precision int8: runs under onnxruntime only; "
                             "detector.runtime is torch (use onnxruntime or auto)")
        from perception.detector import Detector  # torch: only where it runs the network
        from perception.detector.detector import check_device, check_precision

        device = check_device(device, "detector.device")
        precision = check_precision(precision, "detector.precision", device)
        shape = {} if size is None else {"input_size": size[0], "input_height": size[1]}
        return Detector.from_weights(weights, threads=cfg.get("threads"),
                                     conf_threshold=cfg["conf_threshold"],
                                     nms_iou=cfg["nms_iou"], precision=precision,
                                     box_merge=_box_merge(cfg), device=device, **shape).detect
    if isinstance(kind, str) and kind.startswith(ONNX_PREFIX):
        from perception.detector.onnx_detector import OnnxDetector

        return OnnxDetector(kind[len(ONNX_PREFIX):], conf_threshold=cfg["conf_threshold"],
                            nms_iou=cfg["nms_iou"], threads=cfg.get("threads") or 1,
                            box_merge=_box_merge(cfg)).detect
    if is_plugin(kind):
        from perception.plugin_adapters import DetectorAdapter

        return DetectorAdapter(build_plugin(kind, cfg, "detector.kind", "detect"),
                               plugin_name(kind)).detect
    raise InputError(f"detector.kind: {kind!r} is not one of yolo, oracle, onnx:FILE.onnx, "
                     "python:MODULE_OR_FILE.py:FACTORY")


def onnxruntime_installed() -> bool:
    """Whether onnxruntime and onnx (the export) can be imported here."""
    import importlib.util

    return all(importlib.util.find_spec(m) is not None for m in ("onnxruntime", "onnx"))


def _runtime(runtime: str, setting: str, onnx_can_run: bool = True) -> str:
    """``runtime`` checked against :data:`RUNTIMES`; ``auto`` is onnxruntime where it is
    installed and ``onnx_can_run``, else torch."""
    if runtime not in RUNTIMES:
        raise InputError(f"{setting}: {runtime!r} is not one of {', '.join(RUNTIMES)}")
    if runtime != "auto":
        return runtime
    return "onnxruntime" if onnx_can_run and onnxruntime_installed() else "torch"


def detector_runtime(runtime: str, precision: str = "fp32", device: str = "cpu") -> str:
    """The runtime ``detector.runtime`` means here: ``auto`` is onnxruntime where it is
    installed and the network runs on the CPU in fp32 or int8 (or ``auto``), else torch."""
    return _runtime(runtime, "detector.runtime",
                    device == "cpu" and precision in ("fp32", "int8", "auto"))


def detector_precision(precision: str, runtime: str, weights: str | os.PathLike,
                       size: tuple[int, int] | None = None) -> str:
    """The arithmetic ``detector.precision`` means for ``weights`` run by ``runtime``
    (already resolved) at input ``size`` (None: the weights' own): ``auto`` is int8 where
    onnxruntime runs the network and ``NAME-int8.onnx`` beside the weights was made from
    them at that input, else fp32; any other value is itself."""
    if precision != "auto":
        return precision
    if runtime != "onnxruntime":
        return "fp32"
    return "int8" if _int8_fits(Path(weights), size) else "fp32"


def _int8_fits(weights: Path, size: tuple[int, int] | None) -> bool:
    """Whether the weights' int8 model exists, was quantized from them and takes ``size``."""
    from perception.detector.quantize import int8_path

    path = int8_path(weights)
    if not path.is_file():
        return False
    stat, wstat = path.stat(), weights.stat()
    meta = _int8_metadata(str(path.resolve()), stat.st_mtime_ns, stat.st_size,
                          str(weights.resolve()), wstat.st_mtime_ns, wstat.st_size)
    return meta is not None and (size is None or size == meta)


@functools.lru_cache(maxsize=16)
def _int8_metadata(path: str, mtime_ns: int, nbytes: int, weights: str, weights_mtime_ns: int,
                   weights_nbytes: int) -> tuple[int, int] | None:
    """The input size (width, height) of the int8 model at ``path`` when it is an int8
    model quantized from ``weights``, else None (read once per version of both files)."""
    from perception.detector.quantize import check_source

    try:
        import onnx

        model = onnx.load(path, load_external_data=False)
    except Exception:  # no onnx, or an unreadable file: no int8 model for auto, fp32 runs
        return None
    meta = {p.key: p.value for p in model.metadata_props}
    try:
        check_source(Path(path), meta, Path(weights), "detector.precision auto")
        return parse_input_size(meta["input_size"], "input_size")
    except (KeyError, InputError):
        return None


def encoder_runtime(runtime: str) -> str:
    """The runtime ``encoder.runtime`` means here (``auto``: onnxruntime where installed)."""
    return _runtime(runtime, "encoder.runtime")


_EXPORTED: dict[tuple, bytes] = {}  # (weights file, mtime, bytes, what) -> its ONNX


def _export_once(weights: Path, what: tuple, export: Callable[[Path], object],
                 open_onnx: Callable[[Path], T]) -> T:
    """``open_onnx(path)`` of the weights exported to ONNX by ``export(path)``: once per
    file (its resolved name, mtime and size) and ``what`` (the kind and input) per
    process, since a suite builds a stack per scenario, and kept on disk between
    processes (:mod:`perception.onnx_cache`); the file lives in a temporary folder only
    while ``open_onnx`` reads it (onnxruntime reads the file whole)."""
    import tempfile

    from perception.onnx_cache import exported_bytes

    stat = weights.stat()
    key = (str(weights.resolve()), stat.st_mtime_ns, stat.st_size, *what)
    with tempfile.TemporaryDirectory(prefix="perception-onnx-") as tmp:
        path = Path(tmp) / f"{weights.stem}.onnx"
        if key not in _EXPORTED:
            _EXPORTED[key] = exported_bytes(weights, what, export, Path(tmp) / "export.onnx")
        path.write_bytes(_EXPORTED[key])
        return open_onnx(path)


def _exported(weights: Path, cfg: dict, size: tuple[int, int] | None = None):
    """The detector weights exported to ONNX and opened by onnxruntime."""
    from perception.detector.onnx_detector import OnnxDetector

    def export(path: Path) -> None:  # torch loads only when the disk cache misses
        from perception.detector.export import export_onnx

        export_onnx(weights, path, img_size=size)

    return _export_once(
        weights, ("detector", size), export,
        lambda path: OnnxDetector(path, conf_threshold=cfg["conf_threshold"],
                                  nms_iou=cfg["nms_iou"], threads=cfg.get("threads") or 1,
                                  box_merge=_box_merge(cfg)))


def onnx_yolo(weights: Path, cfg: dict, precision: str = "fp32",
              size: tuple[int, int] | None = None):
    """The ``OnnxDetector`` of YOLO ``weights`` under onnxruntime: exported once per
    process (fp32), or the int8 model made from them. ``cfg`` holds ``conf_threshold``,
    ``nms_iou``, ``threads`` and ``box_merge``."""
    if precision == "int8":
        return _int8(weights, cfg, size)
    if precision != "fp32":
        raise InputError("detector.runtime onnxruntime: runs fp32 or int8; "
                         f"detector.precision is {precision!r}")
    return _exported(weights, cfg, size)


def _int8(weights: Path, cfg: dict, size: tuple[int, int] | None):
    """The int8 model made from ``weights`` (``NAME-int8.onnx`` beside it, see
    :mod:`perception.detector.quantize`), opened by onnxruntime."""
    from perception.detector.onnx_detector import OnnxDetector
    from perception.detector.quantize import check_source, int8_path

    path = int8_path(weights)
    if not path.is_file():
        raise InputError(f"detector.precision int8: no int8 model of {weights} at {path}; make "
                         f"it with: perception export onnx --weights {weights} --out {path} "
                         "--int8 --calibrate DATA (a paddysim dataset folder)")
    det = OnnxDetector(path, conf_threshold=cfg["conf_threshold"], nms_iou=cfg["nms_iou"],
                       threads=cfg.get("threads") or 1, box_merge=_box_merge(cfg))
    check_source(path, det.metadata, weights, "detector.precision int8")
    if size is not None and size != (det.input_size, det.input_height):
        raise InputError(f"detector.input_size: the int8 model {path} takes "
                         f"{det.input_size}x{det.input_height}, not {size[0]}x{size[1]}")
    return det


def build_encoder(cfg: dict) -> tuple[Describe | None, str]:
    """(describe, its name) for the ``encoder.*`` settings; describe None = constant.

    ``encoder.runtime`` (the CNN only): ``torch``, or ``onnxruntime``: the weights are
    exported to ONNX (preprocessing included) when the stack is built and run by
    onnxruntime on ``encoder.threads`` intra-op threads: the same descriptors to within
    1e-4 cosine, about 1.5× faster on two AVX2 cores (``perception bench encoder``).
    """
    from perception.tracking import HistogramEncoder

    kind = cfg["kind"]
    weights = Path(cfg["weights"]) if cfg.get("weights") else assets.ENCODER_WEIGHTS
    if kind == "constant":
        return None, "constant"
    if is_plugin(kind):
        from perception.plugin_adapters import EncoderAdapter

        name = plugin_name(kind)
        return EncoderAdapter(build_plugin(kind, cfg, "encoder.kind", "encode"), name), name
    if kind == "histogram" or (kind == "auto" and not weights.is_file()):
        return HistogramEncoder(), "HistogramEncoder"
    if kind not in ("auto", "cnn"):
        raise InputError(f"encoder.kind: {kind!r} is not one of auto, cnn, histogram, "
                         "constant, python:MODULE_OR_FILE.py:FACTORY")
    if not weights.is_file():
        raise InputError(f"{weights}: no appearance-encoder weights there")
    runtime = encoder_runtime(cfg.get("runtime", "torch"))
    threads = cfg.get("threads", 1)
    if runtime == "torch":
        from perception.tracking import AppearanceEncoder

        return AppearanceEncoder.from_weights(weights, threads=threads), "AppearanceEncoder"
    from perception.appearance import onnx_encoder

    def export(path: Path) -> None:  # torch loads only when the disk cache misses
        from perception.tracking import AppearanceEncoder

        onnx_encoder.export_encoder_onnx(AppearanceEncoder.from_weights(weights, threads=threads),
                                         path)

    return _export_once(weights, ("encoder",), export,
                        lambda path: onnx_encoder.OnnxAppearanceEncoder(path,
                                                                        threads=threads or 1)), \
        "AppearanceEncoder"


class BuiltStack(PerceptionStack):
    """A :class:`PerceptionStack` that also knows the names of its parts (for reports)."""

    detector_name: str = "none"
    encoder_name: str = "none"
    tracker_name: str = "none"


def build_stack(config: dict, with_detector: bool = True) -> BuiltStack:
    """Detector (unless ``with_detector`` is False: detections are given per frame),
    encoder and tracker from a full settings dict (see :func:`default_config`)."""
    detect = build_detector(config["detector"]) if with_detector else None
    kind = config["tracker"]["kind"]
    tracker = build_tracker(kind, config["tracker"])
    describe, encoder_name = build_encoder(config["encoder"]) \
        if tracker is not None and uses_appearance(kind) else (None, "none")
    stack = BuiltStack(detect, describe, tracker)
    stack.detector_name = detector_name(config["detector"]["kind"])
    stack.encoder_name = encoder_name
    stack.tracker_name = tracker.name if tracker is not None else "none"
    return stack
