"""Synthetic training data: randomised paddy-field frames with ground-truth boxes.

``paddysim dataset`` renders *episodes* — one :class:`~paddysim.world.world.World` built
from a randomised scenario, several frames taken as its actors move — and writes YOLO
txt, Pascal VOC XML and COCO JSON labels that describe exactly the same boxes.

Modules, one idea each:

- :mod:`.randomize` — the domain-randomisation ranges and the per-episode scenario draw;
- :mod:`.imaging` — image-space effects (exposure, gamma, blur, noise, JPEG);
- :mod:`.labels` — ground truth → label boxes (the scorer's filter) and their file formats;
- :mod:`.episode` — render one episode and write its files atomically;
- :mod:`.summary` — ``coco.json`` and ``dataset.yaml`` from the per-episode records;
- :mod:`.generate` — plan, resume, run over worker processes, progress.
"""

GENERATOR_VERSION = "paddysim-dataset 1.0"

__all__ = ["GENERATOR_VERSION"]
