"""Where the shipped, trained weights live (``assets/models/`` at the project root; see
each file's model card there). ``PERCEPTION_MODELS`` overrides the folder."""

from __future__ import annotations

import os
from pathlib import Path

MODELS_DIR = Path(os.environ.get("PERCEPTION_MODELS",
                                 Path(__file__).resolve().parents[1] / "assets" / "models"))
DETECTOR_WEIGHTS = MODELS_DIR / "yolov3-paddy-lite.pt"
STANDARD_DETECTOR_WEIGHTS = MODELS_DIR / "yolov3-lite.pt"
ENCODER_WEIGHTS = MODELS_DIR / "encoder-small.pt"  # the fast one; encoder.pt is its teacher
