"""Render one episode and write its files: images, YOLO / VOC labels, crops, a record.

An episode is one :class:`World` built from a randomised scenario
(:func:`paddysim.dataset.randomize.plan_episode`); its frames are taken every few steps
as the actors move. Every file is written atomically (temporary file, then rename), and
the episode's record ``meta/episode-NNNNNN.json`` — written last — marks it complete:
a run killed mid-episode re-renders that episode, byte for byte the same.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from paddysim.dataset import imaging, labels
from paddysim.dataset.randomize import EpisodePlan, plan_episode
from paddysim.sensors import groundtruth
from paddysim.sensors.camera import ImageEffects
from paddysim.util.fileio import write_bytes_atomic, write_text_atomic
from paddysim.util.rng import stream
from paddysim.world.bullet import p
from paddysim.world.meshes import ObjCache
from paddysim.world.world import World
from perception.appearance.crops import box_slices


@dataclass(frozen=True)
class Job:
    """What one episode renders: dataset ``seed``, episode ``index``, the global index of
    its first image and how many images, the image size (px), stem width (digits), the
    formats to write, whether to write crops, and whether its actors look alike."""

    seed: int
    index: int
    first_image: int
    frames: int
    width: int
    height: int
    stem_digits: int
    formats: tuple[str, ...]
    crops: bool
    lookalikes: bool = False


def record_path(out: Path, index: int) -> Path:
    """The completion record of episode ``index``."""
    return out / "meta" / f"episode-{index:06d}.json"




@contextmanager
def _episode_meshes() -> Iterator[None]:
    """Remove the mesh files an episode added to the process's OBJ cache when it ends
    (a few MB of seedling tiles per episode would otherwise pile up in the temp folder)."""
    before = set(ObjCache._paths)
    try:
        yield
    finally:
        for key in set(ObjCache._paths) - before:
            Path(ObjCache._paths.pop(key)).unlink(missing_ok=True)


def _restyle(world: World, plan: EpisodePlan) -> None:
    """Per-episode looks the scenario schema has no key for: the sky colours and ripple
    amplitude of the camera's image effects, and colour gains on each actor's parts."""
    cam = world.camera
    if cam is not None and cam.effects is not None:
        cam.effects = ImageEffects(world.camera_cfg, sky_zenith=plan.sky_zenith,
                                   sky_horizon=plan.sky_horizon, ripple_px=plan.ripple_px,
                                   ripples=cam.effects.ripples)
    cid = world.session.client
    for actor in world.actors:
        gain = np.asarray(plan.colour_gain.get(actor.actor_id, (1.0, 1.0, 1.0)))
        body = actor.body
        for k, part in enumerate(body.parts):
            rgb = np.clip(np.asarray(part.rgba[:3]) * gain, 0.0, 1.0)
            p.changeVisualShape(body.uids[k], -1, rgbaColor=[*rgb.tolist(), 1.0],
                                physicsClientId=cid)
            if body.reflect:
                dark = (rgb * body.mirror_darkening).tolist()
                p.changeVisualShape(body.mirror_uids[k], -1, rgbaColor=[*dark, 1.0],
                                    physicsClientId=cid)


# Crops are cut as the tracker cuts them for the appearance CNN (perception's box_slices
# with the encoder's width/height): widened about the box centre to 1:2, clipped to the
# image; a tight crop stretched to 1:2 would train on shapes the tracker never shows it.
CROP_ASPECT = 0.5


def _crop(rgb: NDArray[np.uint8], lb: labels.Label) -> tuple[NDArray[np.uint8], str]:
    """The crop, and the object's box in it (``x1 y1 x2 y2`` px, for ``boxes.txt``)."""
    win = box_slices(rgb.shape, np.array([[lb.x1, lb.y1, lb.x2, lb.y2]]), aspect=CROP_ASPECT)[0]
    if win is None:
        win = (slice(lb.y1, lb.y2), slice(lb.x1, lb.x2))
    y0, x0 = win[0].start, win[1].start
    box = f"{lb.x1 - x0} {lb.y1 - y0} {lb.x2 - x0} {lb.y2 - y0}"
    return np.ascontiguousarray(rgb[win]), box


@dataclass
class Shot:
    """One image of an episode: its index ``k`` in the episode, the world's frame (with its
    segmentation) and ground truth, and the image as stored (``rgb`` after ``look``)."""

    k: int
    frame: object
    gts: list
    rgb: NDArray[np.uint8]
    look: imaging.ImageLook
    actor_map: NDArray[np.int32] | None = None  # (H, W) actor index per pixel, -1 none
    actor_ids: tuple[int, ...] = ()  # actor id of each actor index


def episode_plan(job: Job) -> EpisodePlan:
    """The randomised scenario and looks of ``job``'s episode."""
    return plan_episode(job.seed, job.index, job.frames, job.width, job.height, job.lookalikes)


def episode_frames(job: Job, plan: EpisodePlan | None = None,
                   with_actor_map: bool = False) -> Iterator[Shot]:
    """The images of ``job``'s episode in order (``plan``: its :func:`episode_plan`), each
    drawn from the dataset's seeded streams exactly as :func:`render_episode` stores it
    (the same bytes before JPEG)."""
    plan = plan if plan is not None else episode_plan(job)
    with _episode_meshes(), World(plan.scenario) as world:
        _restyle(world, plan)
        for _ in range(plan.warmup_steps):
            world.step()
        for k in range(job.frames):
            if k:
                for _ in range(plan.steps_per_frame):
                    world.step()
            frame = world.render()
            gts = groundtruth.compute(frame, world.actors, world.uid_to_actor)
            rng = stream(job.seed, f"image-{job.first_image + k}")
            look = imaging.draw_look(rng, plan.sun_intensity)
            rgb = imaging.apply_look(frame.rgb, look, rng)
            amap = groundtruth.actor_map(frame.seg, world.uid_to_actor) if with_actor_map \
                else None
            yield Shot(k, frame, gts, rgb, look, amap,
                       tuple(int(a.actor_id) for a in world.actors))


def render_episode(job: Job, out: Path) -> dict:
    """Render ``job`` into ``out``; returns (and writes) the episode's record:
    ``{"episode", "scenario_seed", "images": [{"stem", "file", "width", "height",
    "labels": [Label fields]}], "crops": {identity: count}}``."""
    images: list[dict] = []
    crop_counts: dict[str, int] = {}
    crop_boxes: dict[str, list[str]] = {}  # identity → lines of its boxes.txt
    plan = episode_plan(job)
    for shot in episode_frames(job, plan):
        k, gts, rgb, look = shot.k, shot.gts, shot.rgb, shot.look
        image_index = job.first_image + k
        stem = f"{image_index:0{job.stem_digits}d}"
        chosen = labels.select(gts)
        write_bytes_atomic(out / "images" / f"{stem}.jpg",
                           imaging.encode_jpeg(rgb, look.jpeg_quality))
        if "yolo" in job.formats:
            write_text_atomic(out / "labels" / f"{stem}.txt",
                              labels.yolo_text(chosen, job.width, job.height))
        if "voc" in job.formats:
            write_text_atomic(out / "voc" / f"{stem}.xml",
                              labels.voc_xml(f"{stem}.jpg", job.width, job.height, chosen))
        if job.crops:
            for lb in labels.select(gts, labels.CROP_MIN_VISIBILITY,
                                    labels.CROP_MIN_HEIGHT):
                identity = f"ep{job.index:06d}-{lb.actor_id}"
                crop, box = _crop(rgb, lb)
                write_bytes_atomic(out / "crops" / identity / f"{k:03d}.jpg",
                                   imaging.encode_jpeg(crop, 90))
                crop_counts[identity] = crop_counts.get(identity, 0) + 1
                crop_boxes.setdefault(identity, []).append(f"{k:03d}.jpg {box}\n")
        images.append({"stem": stem, "file": f"images/{stem}.jpg", "width": job.width,
                       "height": job.height, "labels": [lb.to_json() for lb in chosen]})
    for identity, lines in crop_boxes.items():
        write_text_atomic(out / "crops" / identity / "boxes.txt", "".join(lines))
    record = {"episode": job.index, "scenario_seed": plan.scenario.seed,
              "first_image": job.first_image, "images": images, "crops": crop_counts}
    write_text_atomic(record_path(out, job.index), json.dumps(record, indent=1) + "\n")
    return record
