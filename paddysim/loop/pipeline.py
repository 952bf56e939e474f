"""Perception on simulated frames: detector (YOLO, ONNX, a plug-in or the oracle) →
appearance → tracker, built by :func:`perception.build.build_stack`.

``default_config()`` lists every setting (highway-env style): perception's own plus the
``oracle`` group; ``build(config, seed)`` merges the user's partial config and returns a
:class:`PerceptionPipeline`, a callable ``(frame, ground_truth) -> FrameResult`` that also
keeps per-stage timings. Keys such as ``detector.conf_threshold`` or ``tracker.max_age``
are what ``paddysim sweep --set`` changes.
"""

from __future__ import annotations

import json

from paddysim.loop.oracle import ORACLE, OracleConfig, OracleDetector
from paddysim.loop.stage import FrameResult
from paddysim.sensors.ego_motion import EgoMotion
from paddysim.util.rng import stream
from perception import assets
from perception import build as perception_build
from perception.build import detector_precision, detector_runtime, encoder_runtime, set_dotted
from perception.build import merge_config as _merge
from perception.detector.input_size import parse_input_size
from perception.errors import InputError
from perception.plugins import with_plugin_record
from perception.settings import PERCEPTION, Group, defaults
from perception.tracking.registry import uses_appearance

DEFAULT_WEIGHTS = assets.DETECTOR_WEIGHTS
DEFAULT_ENCODER = assets.ENCODER_WEIGHTS

__all__ = ["DEFAULT_ENCODER", "DEFAULT_WEIGHTS", "SCHEMA", "PerceptionPipeline", "build",
           "default_config", "merge_config", "recorded_settings", "set_dotted"]


# the closed loop's settings schema: perception's groups and the oracle's
SCHEMA = Group("", "the closed loop's perception settings",
               groups={**PERCEPTION.groups, "oracle": ORACLE})


def default_config() -> dict:
    """Every perception setting with its default (perception's and the oracle's)."""
    return defaults(SCHEMA)


def recorded_settings(config: dict) -> dict:
    """What a run records as ``report.json``'s ``perception.settings``: the full perception
    ``config`` with the files it used named (weights left at null are the shipped ones), so
    that a run folder says which detector produced its det.txt. Each plug-in the run
    uses (``python:…`` detector, encoder or tracker, ``onnx:FILE`` detector) adds a
    ``plugin`` entry to its group: :func:`perception.plugins.plugin_record` (spec, name,
    file, sha256, checked options), so that runs can be grouped by stack."""
    # through JSON (anything else as its text): a setting given from Python as, say, a
    # numpy number must not fail the report at the end of a run
    out = json.loads(json.dumps(config, default=str))
    det, enc = out.get("detector", {}), out.get("encoder", {})
    if det.get("kind") == "yolo" and not det.get("weights"):
        det["weights"] = str(DEFAULT_WEIGHTS)
    # the runtime and precision that ran, not "auto" (which depend on what is installed
    # and on the files beside the weights)
    if det.get("kind") == "yolo":
        precision = str(det.get("precision", "fp32"))
        if det.get("runtime") == "auto":
            det["runtime"] = detector_runtime("auto", precision, str(det.get("device", "cpu")))
        if precision == "auto":
            det["precision"] = _recorded_precision(det)
    if enc.get("runtime") == "auto":
        enc["runtime"] = encoder_runtime("auto")
    if enc.get("kind") in ("auto", "cnn") and not enc.get("weights") and DEFAULT_ENCODER.is_file():
        enc["weights"] = str(DEFAULT_ENCODER)
    tracker = out.get("tracker", {}).get("kind")
    # the encoder only when the tracker reads appearance: an unused one is not imported
    used = ("detector", "tracker") + (("encoder",) if isinstance(tracker, str) and
                                      tracker != "none" and uses_appearance(tracker) else ())
    for group in used:
        record = with_plugin_record(group, config[group]).get("plugin") if group in out else None
        if record is not None:
            out[group]["plugin"] = record
    return out


def stack_identity(config: dict) -> dict:
    """What a result of the stack of ``config`` (the pipeline's settings, extra keys such
    as the env's ``pem`` ignored) depends on beyond the settings' text: the sha256 of the
    weight files they resolve to (null weights mean the shipped files, which a release may
    change) and the runtime and precision that run. Resumable results keep it in their
    fingerprint, so that a changed default is never mixed with results of the old one."""
    from pathlib import Path

    from perception.fileio import file_sha256

    record = recorded_settings({k: config[k] for k in SCHEMA.groups if k in config})
    det, enc = record.get("detector", {}), record.get("encoder", {})
    out = {"detector": det.get("kind"), "runtime": det.get("runtime"),
           "precision": det.get("precision")}
    for name, group in (("detector", det), ("encoder", enc)):
        weights = group.get("weights")
        if weights and Path(weights).is_file():
            out[f"{name}_sha256"] = file_sha256(Path(weights))
    return out


def _recorded_precision(det: dict) -> str:
    """``detector.precision auto`` resolved as the stack resolves it (fp32 where the
    weights are missing or the input size is refused: the stack's build reports those)."""
    try:
        size = det.get("input_size")
        size = None if size is None else parse_input_size(size, "detector.input_size")
        return detector_precision("auto", str(det["runtime"]), det["weights"], size)
    except (InputError, OSError):
        return "fp32"


def merge_config(user: dict | None, base: dict | None = None, where: str = "config",
                 prefix: str = "") -> dict:
    """``base`` (default: :func:`default_config`) updated with ``user``, every value checked
    against :data:`SCHEMA`; a bad key or value is an InputError naming it."""
    return _merge(user, base, where, schema=SCHEMA, prefix=prefix)


class PerceptionPipeline:
    """Detector → encoder → tracker for one run (a :class:`perception.stack.PerceptionStack`
    fed with simulator frames; the oracle detector reads the frame's ground truth)."""

    def __init__(self, config: dict, seed: int) -> None:
        self.config = config
        self.settings = recorded_settings(config)  # report.json's perception.settings
        self.kind = config["detector"]["kind"]
        self.oracle = None
        if self.kind == "oracle":
            try:
                oracle_cfg = OracleConfig(**config["oracle"])
            except TypeError as err:
                raise InputError(f"oracle settings: {err}") from None
            self.oracle = OracleDetector(oracle_cfg, stream(seed, "oracle"))
        self.stack = perception_build.build_stack(config, with_detector=self.oracle is None)
        self.tracker = self.stack.tracker
        self.encoder = self.stack.describe
        # the camera's image motion between frames, from its pose (tracker.ego_motion)
        self.ego_motion = EgoMotion() if config["tracker"]["ego_motion"] and \
            self.tracker is not None else None
        self.info = {"detector": self.stack.detector_name, "encoder": self.stack.encoder_name,
                     "tracker": self.stack.tracker_name}

    @property
    def encoder_name(self) -> str:
        return self.info["encoder"]

    def __call__(self, frame, gts: list) -> FrameResult:
        from perception.tracking import CameraModel

        given = None
        if self.oracle is not None:
            given = self.oracle(frame.rgb.shape[1], frame.rgb.shape[0], gts)
        if self.ego_motion is not None:
            self.tracker.apply_ego_motion(self.ego_motion(frame))
        out = self.stack.step(frame.rgb, given,
                              camera=CameraModel(frame.K, frame.world_from_camera))
        return FrameResult(out.detections, out.tracks, out.features)

    def timing_ms(self) -> dict[str, float]:
        """Median ms per frame of each stage."""
        return self.stack.timing_ms()


def build(config: dict | None, seed: int) -> PerceptionPipeline:
    return PerceptionPipeline(merge_config(config), seed)
