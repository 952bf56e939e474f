"""Inference: letterbox → network → decode → confidence threshold → class-aware NMS.

``Detector(images)`` takes RGB uint8 ``(H, W, 3)`` arrays of any size and returns, per
image, a float32 ``(N, 6)`` array ``x1, y1, x2, y2, score, class`` in original-image pixels
(score = objectness × class probability, class 0 = person, 1 = water_buffalo).

``precision="bf16"`` runs the network in bfloat16 (weights and activations; boxes are
decoded in float32). On a CPU with native bfloat16 (AVX512-BF16 / AMX, which oneDNN uses)
that makes the full-width models about 3× and the lite one about 1.5× faster, at a relative
error of a few 1e-3 on the raw maps; without native support it is refused, since emulated
bfloat16 is slower than float32.

``device="cuda"`` runs the network (and box decoding) on the GPU that torch sees; the
letterbox, threshold and NMS stay on the CPU, so the boxes come back as the same numpy
arrays. On a GPU, bf16 needs no CPU support. ``cpu`` (the default) is unchanged.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Sequence

import numpy as np
import torch

from perception import CLASS_NAMES
from perception.detector.decode import decode
from perception.detector.letterbox import letterbox, to_tensor_batch
from perception.detector.model import YOLOv3
from perception.detector.nms import check_box_merge
from perception.detector.postprocess import postprocess as postprocess  # its old home
from perception.detector.weights import load_weights
from perception.errors import InputError

PRECISIONS = ("fp32", "bf16")
DEVICES = ("cpu", "cuda")


def bf16_supported() -> bool:
    """Whether oneDNN runs bfloat16 natively on this CPU (AVX512-BF16 or AMX)."""
    try:
        return bool(torch.backends.mkldnn.is_available()
                    and torch.ops.mkldnn._is_mkldnn_bf16_supported())
    except (AttributeError, RuntimeError):
        return False


def check_device(device: str, where: str = "device") -> str:
    """``device`` (``cpu`` or ``cuda``) if torch can run on it here, else an
    :class:`InputError` naming ``where``."""
    if device not in DEVICES:
        raise InputError(f"{where}: {device!r} is not one of {', '.join(DEVICES)}.")
    if device == "cuda" and not torch.cuda.is_available():
        raise InputError(f"{where}: 'cuda' needs a GPU that torch sees, and this torch "
                         f"({torch.__version__}) sees none; use cpu.")
    return device


def check_precision(precision: str, where: str = "precision", device: str = "cpu") -> str:
    """``precision`` if it is usable on ``device`` here, else an :class:`InputError`
    naming ``where`` (bf16 on the CPU needs native bfloat16; a CUDA GPU has it)."""
    if precision not in PRECISIONS:
        raise InputError(f"{where}: {precision!r} is not one of {', '.join(PRECISIONS)}.")
    if precision == "bf16" and device == "cpu" and not bf16_supported():
        raise InputError(f"{where}: 'bf16' needs a CPU with native bfloat16 (AVX512-BF16 or "
                         "AMX), which this one lacks; use fp32.")
    return precision


class Detector:
    """A ready-to-run detector around a :class:`YOLOv3` network.

    Attributes:
        input_size: network input width in pixels (multiple of 32).
        input_height: network input height in pixels (``input_size`` for a square input).
        class_names: names of class ids 0 … C-1.
        config_name: the network's config (``yolov3-paddy-lite`` ...).
        conf_threshold: minimum score kept (0–1).
        nms_iou: IoU above which a lower-scoring box of the same class is dropped.
        max_detections: cap on boxes returned per image.
        box_merge: IoU above which a kept box averages its cluster (0 = plain NMS).
        precision: ``fp32`` or ``bf16`` (the network's arithmetic; see the module docstring).
        device: ``cpu`` or ``cuda``: where the network and the decoding run.
    """

    def __init__(
        self,
        model: YOLOv3,
        class_names: Sequence[str] = CLASS_NAMES,
        input_size: int | None = None,
        input_height: int | None = None,
        threads: int | None = None,
        conf_threshold: float = 0.25,
        nms_iou: float = 0.45,
        max_detections: int = 300,
        fuse: bool = True,
        precision: str = "fp32",
        box_merge: float = 0.0,
        device: str = "cpu",
    ) -> None:
        self.device = check_device(device)
        self.precision = check_precision(precision, device=self.device)
        if threads is not None:
            torch.set_num_threads(int(threads))
        # no size given: the model's own (square or 4:3); a width alone: a square of it
        self.input_size = int(input_size or model.input_size)
        self.input_height = int(input_height or (model.input_height if input_size is None
                                                 else self.input_size))
        if self.input_size % 32 or self.input_height % 32:
            raise ValueError("input size must be a multiple of 32, got "
                             f"{self.input_size}x{self.input_height}")
        self.class_names = tuple(class_names)
        self.config_name = model.config.name
        self.conf_threshold = float(conf_threshold)
        self.nms_iou = float(nms_iou)
        self.max_detections = int(max_detections)
        self.box_merge = check_box_merge(box_merge)
        # BN folding and bf16 work on a copy, so that the caller's model stays trainable
        if fuse or self.precision != "fp32":
            model = copy.deepcopy(model)
        model = model.eval().fuse() if fuse else model.eval()
        # anchors are input pixels at every input size: the net's size offsets were learned
        # against them (rescaling them with the input blew boxes up 1.25x at 640x480)
        self._anchors = model.anchors.float()
        self._dtype = torch.bfloat16 if self.precision == "bf16" else torch.float32
        self.model = model.to(memory_format=torch.channels_last, dtype=self._dtype)
        self.model.anchors = model.anchors.float()  # pixels stay float32: only the net is bf16
        if self.device != "cpu":
            self.model = self.model.to(self.device)
            self._anchors = self._anchors.to(self.device)

    @classmethod
    def from_weights(
        cls,
        path: str | os.PathLike,
        threads: int | None = None,
        conf_threshold: float = 0.25,
        nms_iou: float = 0.45,
        config: str | None = None,
        **kwargs: object,
    ) -> Detector:
        """Load a weights file (see weights.py); a bad file raises :class:`InputError`.

        ``config``, when given, must match the file's config name.
        """
        model, info = load_weights(path, expected_config=config)
        return cls(model, class_names=info["class_names"], threads=threads,
                   conf_threshold=conf_threshold, nms_iou=nms_iou, **kwargs)  # type: ignore[arg-type]

    def raw(self, batch: torch.Tensor) -> torch.Tensor:
        """``(B, 3, H, W)`` float in [0, 1] → decoded ``(B, N, 5 + C)`` in input pixels
        (on :attr:`device`)."""
        with torch.inference_mode():
            if self.device != "cpu":
                batch = batch.to(self.device, non_blocking=True)
            x = batch.to(self._dtype).contiguous(memory_format=torch.channels_last)
            maps = [m.float() for m in self.model(x)]
            return decode(maps, self._anchors, self.model.strides, self.model.num_classes,
                          self.model.config.xy_scale)

    def __call__(self, images: Sequence[np.ndarray]) -> list[np.ndarray]:
        """Detect in a batch of RGB uint8 ``(H, W, 3)`` images; one ``(N, 6)`` array each."""
        if len(images) == 0:
            return []
        size = (self.input_size, self.input_height)
        boxed, infos = zip(*(letterbox(np.asarray(im), size) for im in images), strict=True)
        preds = self.raw(torch.from_numpy(to_tensor_batch(list(boxed)))).cpu().numpy()
        return [self._postprocess(p, info) for p, info in zip(preds, infos, strict=True)]

    def detect(self, image: np.ndarray) -> np.ndarray:
        """Detect in one image; ``(N, 6)`` float32 ``x1, y1, x2, y2, score, class``."""
        return self([image])[0]

    def _postprocess(self, pred: np.ndarray, info: object) -> np.ndarray:
        """One image's ``(N, 5 + C)`` decoded rows → thresholded, NMS'd ``(K, 6)``."""
        return postprocess(pred, info, self.conf_threshold, self.nms_iou, self.max_detections,
                           self.box_merge)
