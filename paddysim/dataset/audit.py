"""How much of a label's box the image does not show: each label against the box of its
actor's pixels without small detached fragments (``core``) and, further, without parts
thinner than 3 px (``opened``); and a detector's fit against each of the three.

A label (``groundtruth``'s visible box) spans every pixel the renderer gives the actor:
a few pixels of a hand between seedling rows, a leg seen apart from the body, or a 1-px
tool handle set its edges as much as the body does. Blur and noise come after the mask,
so such parts may be invisible in the image. If a detector's boxes fit the core boxes
much better than the labels, the labels cap the box figures; if not, the network does.

The images are rendered as ``paddysim dataset`` renders them (same seed, same bytes
before JPEG; the detector sees them JPEG-decoded, as it does a dataset folder).
Matching is misses.py's: per image and class, greedy by IoU, one detection per object,
IoU ≥ 0.5, at the detector's confidence threshold.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import cv2
import numpy as np

from paddysim.dataset import imaging, labels
from paddysim.dataset.episode import Job, episode_frames
from paddysim.dataset.misses import HEIGHT_BANDS, MATCH_IOU, match_image
from perception.boxes import iou_xyxy

FRAGMENT_SHARE = 0.1  # a detached part with fewer pixels than this share of the largest is dropped
OPEN_PX = 3  # the opening's square side: parts thinner than this are dropped
BOXES = ("label", "core", "opened")


def _box(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    """Bounding box of a boolean (H, W) mask as x1, y1, x2, y2 (x2, y2 exclusive, as the
    labels'), None when empty."""
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if not len(rows):
        return None
    return int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1


def core_boxes(mask: np.ndarray) -> tuple[tuple[int, int, int, int], tuple[int, int, int, int]]:
    """(core, opened) boxes of an actor's boolean (H, W) pixel mask (not empty).

    core: the 8-connected parts of at least :data:`FRAGMENT_SHARE` of the largest part's
    pixels. opened: core after a morphological opening with an :data:`OPEN_PX` square (the
    core box when nothing is left)."""
    n, comp, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    areas = stats[1:, cv2.CC_STAT_AREA]
    keep = np.flatnonzero(areas >= FRAGMENT_SHARE * areas.max()) + 1
    kept = np.isin(comp, keep)
    core = _box(kept)
    opened = cv2.morphologyEx(kept.astype(np.uint8), cv2.MORPH_OPEN,
                              np.ones((OPEN_PX, OPEN_PX), np.uint8)).astype(bool)
    assert core is not None
    return core, _box(opened) or core


def audit_rows(jobs: Iterable[Job], detect: Callable[[np.ndarray], np.ndarray] | None = None
               ) -> list[dict]:
    """One row per label of every image of ``jobs``: class, height (px), visibility, the
    three boxes, the IoU of the label with the core and opened boxes, and with ``detect``
    (RGB image → (D, 6) x1, y1, x2, y2, score, class) the matched detection's IoU against
    each box (0 when unmatched)."""
    rows: list[dict] = []
    for job in jobs:
        for shot in episode_frames(job, with_actor_map=True):
            chosen = labels.select(shot.gts)
            if not chosen:
                continue
            index = {aid: i for i, aid in enumerate(shot.actor_ids)}
            boxes = {"label": [], "core": [], "opened": []}
            for lb in chosen:
                core, opened = core_boxes(shot.actor_map == index[lb.actor_id])
                boxes["label"].append((lb.x1, lb.y1, lb.x2, lb.y2))
                boxes["core"].append(core)
                boxes["opened"].append(opened)
            arrays = {k: np.asarray(v, float).reshape(-1, 4) for k, v in boxes.items()}
            matched: dict[str, np.ndarray] = {}
            if detect is not None:
                jpeg = imaging.encode_jpeg(shot.rgb, shot.look.jpeg_quality)
                bgr = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
                dets = np.asarray(detect(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)), float)
                classes = np.array([[lb.class_id] for lb in chosen], float)
                for name, arr in arrays.items():
                    matched[name] = match_image(np.hstack([classes, arr]), dets.reshape(-1, 6))
            for j, lb in enumerate(chosen):
                row = {"class_id": lb.class_id, "height": lb.y2 - lb.y1,
                       "visibility": lb.visibility, "blur_px": int(shot.look.blur_px),
                       "noise_sigma": float(shot.look.noise_sigma),
                       **{f"{k}_box": list(boxes[k][j]) for k in BOXES},
                       "iou_label_core": float(iou_xyxy(arrays["label"][j:j + 1],
                                                       arrays["core"][j:j + 1])[0, 0]),
                       "iou_label_opened": float(iou_xyxy(arrays["label"][j:j + 1],
                                                         arrays["opened"][j:j + 1])[0, 0])}
                for name, ious in matched.items():
                    row[f"det_iou_{name}"] = float(ious[j])
                rows.append(row)
    return rows


def _stats(rows: list[dict]) -> dict:
    """The figures of one group of rows (see :func:`summarise`)."""
    if not rows:
        return {"n": 0}
    out: dict = {"n": len(rows)}
    for key in ("iou_label_core", "iou_label_opened"):
        v = np.array([r[key] for r in rows])
        out[key] = {"median": round(float(np.median(v)), 4), "mean": round(float(v.mean()), 4),
                    "share_below_0.9": round(float((v < 0.9).mean()), 4),
                    "share_below_0.8": round(float((v < 0.8).mean()), 4)}
    if "det_iou_label" in rows[0]:
        for name in BOXES:
            v = np.array([r[f"det_iou_{name}"] for r in rows])
            hit = v >= MATCH_IOU
            out[f"det_{name}"] = {
                "recall": round(float(hit.mean()), 4),
                "mIoU_matched": round(float(v[hit].mean()), 4) if hit.any() else None,
                "mIoU_strict": round(float(v.mean()), 4)}
    return out


def summarise(rows: list[dict], class_names: tuple[str, ...]) -> dict:
    """``all``, per class name and per height band (px): ``n``; for ``iou_label_core`` and
    ``iou_label_opened`` the median, mean and the shares below 0.9 and 0.8; with a
    detector, per box kind ``det_{label,core,opened}`` its recall, matched and strict mIoU
    (misses count 0 in the strict one). Also ``sharp`` / ``motion-blurred`` images and
    those with sensor noise of sigma ≥ 4 (8-bit levels)."""
    out = {"all": _stats(rows)}
    for cid, name in enumerate(class_names):
        out[name] = _stats([r for r in rows if r["class_id"] == cid])
    for band, (lo, hi) in HEIGHT_BANDS.items():
        out[band] = _stats([r for r in rows if lo <= r["height"] < hi])
    # the image effects applied after the mask: motion blur, and strong sensor noise
    out["sharp"] = _stats([r for r in rows if r["blur_px"] == 0])
    out["motion-blurred"] = _stats([r for r in rows if r["blur_px"] > 0])
    out["noise>=4"] = _stats([r for r in rows if r["noise_sigma"] >= 4.0])
    return out
