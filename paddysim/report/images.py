"""Images for report pages: files embedded as ``data:`` URIs, frames taken from a run's
video, and thumbnails with boxes drawn on them (RGB ``(H, W, 3)`` uint8 throughout)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from paddysim.report.html import data_uri
from perception.annotate import DET_BLUE, ID_GREEN, TRACK_WHITE, draw_box

HAZARD_YELLOW = (255, 220, 0)
THUMB_WIDTH = 360  # px: four to a row on a wide screen
_MIME = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg"}


def file_uri(path: Path) -> str:
    """An image file (PNG or JPEG) as a ``data:`` URI."""
    return data_uri(path.read_bytes(), _MIME[path.suffix.lower()])


def jpeg_bytes(rgb: np.ndarray, quality: int = 85) -> bytes:
    """``rgb`` encoded as JPEG (deterministic for the same pixels)."""
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise ValueError("could not encode a thumbnail")
    return buf.tobytes()


def jpeg_uri(rgb: np.ndarray, quality: int = 85) -> str:
    """``rgb`` encoded as JPEG as a ``data:`` URI."""
    return data_uri(jpeg_bytes(rgb, quality), "image/jpeg")


def video_frames(path: Path, wanted: set[int]) -> dict[int, np.ndarray]:
    """Frames of a video by 0-based index (those it holds of ``wanted``), decoded in
    order up to the last one wanted; an unreadable video gives none (the thumbnails then
    fall back to a plain canvas)."""
    out: dict[int, np.ndarray] = {}
    if not wanted or not path.is_file():
        return out
    import imageio.v2 as iio

    try:
        reader = iio.get_reader(str(path), "ffmpeg")
    except Exception:  # noqa: BLE001 - a broken video must not stop the report
        return out
    last = max(wanted)
    try:
        for i, frame in enumerate(reader):
            if i in wanted:
                out[i] = np.ascontiguousarray(frame[..., :3])
            if i >= last:
                break
    except Exception:  # noqa: BLE001 - a truncated video: keep the frames read so far
        pass
    finally:
        reader.close()
    return out


def canvas(width: int, height: int) -> np.ndarray:
    """A grey stand-in frame for a run without video."""
    return np.full((height, width, 3), 96, np.uint8)


def thumbnail(rgb: np.ndarray, hazard: np.ndarray | None, dets: np.ndarray,
              tracks: list[tuple[int, np.ndarray]], label: str) -> np.ndarray:
    """A copy of ``rgb`` with boxes (``x1, y1, x2, y2`` px) drawn — detections blue,
    tracks white with their id in green (the paper's colours), the hazard's ground-truth
    box yellow and thick — and ``label`` on top, scaled to :data:`THUMB_WIDTH`."""
    img = rgb.copy()
    for d in dets:
        draw_box(img, d, DET_BLUE, 2)
    for ident, box in tracks:
        draw_box(img, box, TRACK_WHITE, 1)
        cv2.putText(img, f"ID {ident}", (int(round(box[0])), max(10, int(round(box[1])) - 3)),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.45, ID_GREEN, 1, cv2.LINE_AA)
    if hazard is not None:
        draw_box(img, hazard, HAZARD_YELLOW, 3)
    h, w = img.shape[:2]
    scale = THUMB_WIDTH / w
    img = cv2.resize(img, (THUMB_WIDTH, max(1, int(round(h * scale)))),
                     interpolation=cv2.INTER_AREA)
    cv2.rectangle(img, (0, 0), (THUMB_WIDTH, 18), (0, 0, 0), -1)
    cv2.putText(img, label[:60], (4, 13), cv2.FONT_HERSHEY_SIMPLEX, 0.42, HAZARD_YELLOW, 1,
                cv2.LINE_AA)
    return img

