"""Ground truth → the labelled boxes of one image, and their YOLO / VOC text.

Which objects are labelled (the scorer's don't-care rule, see
``perception.metrics.score.gt_classes_and_care``): an actor with a visible box whose
visibility (seen pixels / silhouette pixels) is at least ``MIN_VISIBILITY`` and whose
visible box is at least ``MIN_HEIGHT`` px tall. Smaller or more hidden actors are left out
of the labels altogether (the detector is neither rewarded nor punished for them at
scoring time either).

Boxes are the *visible* boxes: whole pixels ``x1, y1, x2, y2`` with ``x2``/``y2``
exclusive (continuous pixel coordinates, (0, 0) the image's top-left corner), so all
three formats carry the same integers: VOC ``xmin ymin xmax ymax`` = ``x1 y1 x2 y2``,
COCO ``bbox`` = ``[x1, y1, x2 - x1, y2 - y1]``, YOLO = the same box normalised.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from xml.sax.saxutils import escape

from perception import CLASS_NAMES

MIN_VISIBILITY = 0.25
MIN_HEIGHT = 10.0  # px
CROP_MIN_VISIBILITY = 0.5
CROP_MIN_HEIGHT = 24.0  # px


@dataclass(frozen=True)
class Label:
    """One labelled object: model class index (0 person, 1 water_buffalo), the visible
    box in whole pixels, the simulator's actor id, and facts kept for analysis."""

    class_id: int
    x1: int
    y1: int
    x2: int
    y2: int
    actor_id: int
    visibility: float
    truncated: bool
    distance: float
    posture: str

    @property
    def name(self) -> str:
        return CLASS_NAMES[self.class_id]

    @property
    def height(self) -> int:
        return self.y2 - self.y1

    def to_json(self) -> dict:
        return asdict(self)


def select(gts: list, min_visibility: float = MIN_VISIBILITY,
           min_height: float = MIN_HEIGHT) -> list[Label]:
    """The labels for one frame from ``groundtruth.compute``'s list, in actor order."""
    out = []
    for g in gts:
        if g.visible_box is None or g.visibility < min_visibility:
            continue
        x1, y1, x2, y2 = (int(round(v)) for v in g.visible_box)
        if y2 - y1 < min_height or x2 <= x1:
            continue
        out.append(Label(class_id=g.class_id, x1=x1, y1=y1, x2=x2, y2=y2,
                         actor_id=int(g.actor_id), visibility=float(g.visibility),
                         truncated=bool(g.truncation > 0.0), distance=float(g.distance),
                         posture=str(g.posture)))
    return out


def yolo_text(labels: list[Label], width: int, height: int) -> str:
    """``class cx cy w h`` per line, normalised to 0..1 (6 decimals: < 0.001 px error at
    4096 px); empty text for an image without objects."""
    lines = []
    for lb in labels:
        cx, cy = (lb.x1 + lb.x2) / 2 / width, (lb.y1 + lb.y2) / 2 / height
        w, h = (lb.x2 - lb.x1) / width, (lb.y2 - lb.y1) / height
        lines.append(f"{lb.class_id} {cx:.6f} {cy:.6f} {w:.6f} {h:.6f}")
    return "".join(line + "\n" for line in lines)


def voc_xml(filename: str, width: int, height: int, labels: list[Label],
            folder: str = "images") -> str:
    """A Pascal VOC annotation as LabelImg writes it (``difficult`` 0, ``truncated`` 1
    when part of the body lies outside the image)."""
    objects = "".join(
        f"\t<object>\n\t\t<name>{lb.name}</name>\n\t\t<pose>Unspecified</pose>\n"
        f"\t\t<truncated>{int(lb.truncated)}</truncated>\n\t\t<difficult>0</difficult>\n"
        f"\t\t<bndbox>\n\t\t\t<xmin>{lb.x1}</xmin>\n\t\t\t<ymin>{lb.y1}</ymin>\n"
        f"\t\t\t<xmax>{lb.x2}</xmax>\n\t\t\t<ymax>{lb.y2}</ymax>\n\t\t</bndbox>\n"
        f"\t</object>\n" for lb in labels)
    return (f"<annotation>\n\t<folder>{escape(folder)}</folder>\n"
            f"\t<filename>{escape(filename)}</filename>\n"
            f"\t<path>{escape(folder)}/{escape(filename)}</path>\n"
            f"\t<source>\n\t\t<database>paddysim</database>\n\t</source>\n"
            f"\t<size>\n\t\t<width>{width}</width>\n\t\t<height>{height}</height>\n"
            f"\t\t<depth>3</depth>\n\t</size>\n\t<segmented>0</segmented>\n"
            f"{objects}</annotation>\n")
