"""The report page of a run folder (``report.json``, ``gt.jsonl``, ``det.txt``,
``tracks.txt``, the plots and ``video.mp4``): scores, per-stage timing, each hazard's
figures, thumbnails of its critical moments with boxes drawn, the plots and the video."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from paddysim.loop.run_folder import RunFolder
from paddysim.report import images, moments
from paddysim.report.html import Page
from perception.mot_io import xywh_to_xyxy
from perception.yamlio import read_yaml

TRACKING = ("MOTA", "IDF1", "HOTA", "DetA", "AssA", "MOTP", "IDSW", "Frag", "FP", "FN",
            "MT", "PT", "ML")
DETECTION = ("mIoU", "mIoU_matched", "AP50", "precision", "recall", "TP", "FP", "FN")
_GT_NEEDS = ("frame", "actor_id", "class_name", "visible_box", "distance")


def build(folder: Path, title_prefix: str = "Run") -> Page:
    """The page of the run folder ``folder`` (InputError for a malformed file)."""
    run = RunFolder(folder)
    report = run.report()
    page = Page(f"{title_prefix}: {report.get('scenario', folder.name)}")
    perception = report.get("perception") or {}
    page.table(["field", "value"], [
        ("scenario", report.get("scenario")), ("seed", report.get("seed")),
        ("frames", report.get("frames")), ("detector", perception.get("detector")),
        ("encoder", perception.get("encoder")), ("tracker", perception.get("tracker"))])
    _scores(page, report)
    _timing(page, report.get("timing") or {})
    for w in report.get("warnings") or []:
        page.para(f"warning: {w}", "note")
    _hazards(page, run, report)
    plots = [p for p in (report.get("plots") or []) if isinstance(p, str)]
    plots = sorted(set(plots) | {p.name for p in folder.glob("*.png")})
    if plots:
        page.heading("Plots")
        for name in plots:
            if (folder / name).is_file():
                page.image(images.file_uri(folder / name), name)
    if (folder / "video.mp4").is_file():
        page.heading("Video")
        page.video("video.mp4", "video.mp4 (detections blue, tracks white, ids green)")
    page.heading("Files")
    page.link_list((p.name, p.name) for p in sorted(folder.iterdir())
                   if p.is_file() and not p.name.startswith(".") and p.name != "report.html")
    return page


def _scores(page: Page, report: dict) -> None:
    trk, det = report.get("tracking"), report.get("detection")
    timing = report.get("timing") or {}
    if trk:
        page.heading("Tracking")
        page.table(TRACKING, [[trk.get(k) for k in TRACKING]])
    if det:
        page.heading("Detection")
        page.table(DETECTION, [[det.get(k) for k in DETECTION]])
        for key, label in (("per_class", "class"), ("per_distance", "distance (m)")):
            groups = det.get(key)
            if isinstance(groups, dict) and groups:
                cols = ("mIoU", "recall", "precision", "n_gt", "TP", "FN")
                page.table([label, *cols], [[g, *[(groups[g] or {}).get(c) for c in cols]]
                                            for g in sorted(groups)])
    fps = [(k, timing.get(k)) for k in ("e2e_fps", "render_fps") if k in timing]
    if fps:
        page.heading("Speed")
        page.table(["frames per second", "value"], fps)


def _timing(page: Page, timing: dict) -> None:
    """Every per-stage figure of ``report.json``'s ``timing`` (nested ones flattened)."""
    rows = []
    for key in sorted(timing):
        value = timing[key]
        if isinstance(value, dict):
            rows += [(f"{key}.{k}", value[k]) for k in sorted(value)]
        elif key not in ("e2e_fps", "render_fps"):
            rows.append((key, value))
    if rows:
        page.heading("Per-stage timing (ms a frame unless named otherwise)")
        page.table(["stage", "value"], rows)


def _hazards(page: Page, run: RunFolder, report: dict) -> None:
    if not run.has("gt.jsonl"):
        return
    gt = run.ground_truth(run.frames, _GT_NEEDS)
    det_f, det_b = np.zeros(0, int), np.zeros((0, 4))
    if run.has("det.txt"):
        d = run.detections(run.frames)
        det_f, det_b = d[:, 0].astype(int), xywh_to_xyxy(d[:, 2:6])
    trk_f, trk_i, trk_b = np.zeros(0, int), np.zeros(0, int), np.zeros((0, 4))
    if run.has("tracks.txt"):
        t = run.tracks()
        trk_f, trk_i, trk_b = t.frame, t.id, xywh_to_xyxy(t.box)
    hazards, found = moments.analyse(gt, det_f, det_b, trk_f, trk_i, trk_b)
    if not hazards:
        return
    page.heading("Hazards")
    page.table(["actor", "class", "first visible", "first detected", "at (m)",
                "first tracked", "closest frame", "min distance (m)", "ID switches",
                "track ids"],
               [[h.actor_id, h.class_name, h.first_visible, h.first_detected,
                 h.detected_distance, h.first_tracked, h.closest_frame, h.min_distance,
                 h.id_switches, list(h.track_ids)] for h in hazards])
    chosen = moments.pick(hazards, found)
    frames = images.video_frames(run.dir / "video.mp4", {m.frame - 1 for m in chosen})
    width, height = _size(run.dir / "scenario.yaml")
    page.heading("Critical moments")
    if not frames:
        page.para("no video in this folder: boxes drawn on a grey canvas", "note")
    for m in chosen:
        rgb = frames.get(m.frame - 1)
        rgb = rgb if rgb is not None else images.canvas(width, height)
        recs = {r["actor_id"]: r for r in gt.get(m.frame, [])}
        box = recs.get(m.actor_id, {}).get("visible_box")
        sel = trk_f == m.frame
        thumb = images.thumbnail(rgb, None if box is None else np.array(box),
                                 det_b[det_f == m.frame],
                                 list(zip(trk_i[sel].tolist(), trk_b[sel], strict=True)),
                                 f"{m.kind}: actor {m.actor_id}")
        page.image(images.jpeg_uri(thumb), m.text, images.THUMB_WIDTH)


def _size(path: Path) -> tuple[int, int]:
    """The camera's image size in ``scenario.yaml`` (640×480 when it does not say)."""
    try:
        data, _ = read_yaml(path, "scenario")
        cam = data.get("camera") or {}
        w, h = int(cam.get("width", 640)), int(cam.get("height", 480))
        return (w, h) if 8 <= w <= 8192 and 8 <= h <= 8192 else (640, 480)
    except Exception:  # noqa: BLE001 - only the canvas size depends on it
        return 640, 480
