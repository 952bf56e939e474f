"""Render and perceive the scenes of a detection-area map, and score each trial in them.

A :class:`SceneRunner` holds one world (the still machine on its pass, a pool of farmers
and buffaloes: the looks) and one perception stack, built once per process. For each
scene it places the scene's trials' actors (the rest wait out of view behind the
machine), renders ``frames`` camera frames, runs the stack on each with a fresh tracker,
and scores every trial on its own against its actor's ground truth:

- detected: a detection of the actor's class matches its box at IoU >= ``min_iou`` in the
  first frame (one matching over all the frame's actors, :func:`match_boxes`);
- the box IoU and the ground-position error (m) of that detection: its bottom centre
  through the camera (:func:`ground_positions`) against the actor's root;
- confirmed: the first frame (from 0) in which a track the tracker reports matches the
  actor the same way, or None.

Everything a scene draws comes from generators named after the scene, so a scene's result
does not depend on which process ran it or what ran before it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from paddysim.envs.geometry import FRONT
from paddysim.hazard.plan import Scene, Settings, Trial
from paddysim.scenario import Scenario, schema
from paddysim.util.rng import stream
from paddysim.world.world import PASS_WIDTH

MARGIN = 4.0  # m between the field's edge and the first pass (the scenario default)
START_ALONG = 8.0  # m of the row behind the machine


@dataclass(frozen=True)
class TrialResult:
    """What one trial gave (see the module doc); ``None`` where it does not apply."""

    trial: int
    rendered: bool
    in_image: bool
    detected: bool
    iou: float | None
    position_error_m: float | None
    confirm_frame: int | None
    visibility: float | None


def area_scenario(settings: Settings) -> Scenario:
    """The scenario of the map's world: the machine still on a pass with planted passes to
    its right (earlier passes) and open water to its left, the lateral span of the grid
    inside the field, ``pool`` farmers and buffaloes waiting behind the machine."""
    g = settings.grid
    start_pass = max(2, math.ceil((-g.lateral[0] + 2.0) / PASS_WIDTH))
    start_pass += start_pass % 2  # an even pass heads +x: the planted passes lie to the right
    passes = start_pass + max(1, math.ceil((g.lateral[1] + 2.0) / PASS_WIDTH)) + 1
    row_length = max(50.0, START_ALONG + FRONT + g.ahead[1] + 12.0)
    n_f, n_b = settings.pool
    actors = [{"kind": "farmer", "start": [-20.0 - 2.0 * i, -3.0]} for i in range(n_f)] + \
             [{"kind": "buffalo", "start": [-20.0 - 4.0 * i, 3.0]} for i in range(n_b)]
    raw = {
        "description": "detection-area map: the still machine, targets placed ahead",
        "seed": settings.seed,
        "duration": 1.0,
        "camera": {"jitter_pitch_deg": settings.jitter_deg,
                   "jitter_roll_deg": settings.jitter_deg},
        "field": {"size": [row_length + 2 * MARGIN + 4.0,
                           passes * PASS_WIDTH + 2 * MARGIN + 4.0]},
        "transplanter": {"speed": 0.0, "start_pass": start_pass, "start_along": START_ALONG,
                         "passes": passes, "row_length": row_length, "margin": MARGIN},
        "actors": actors,
    }
    data = schema.validate(raw, "<detection-area>", {})
    return Scenario("detection-area", Path("<detection-area>"), data)


class SceneRunner:
    """One world and one perception stack for many scenes (see the module doc)."""

    def __init__(self, settings: Settings, trials: list[Trial], config: dict) -> None:
        from paddysim.loop import pipeline
        from paddysim.world.world import World

        self.settings, self.trials, self.config = settings, trials, config
        self.world = World(area_scenario(settings))
        self.pipeline = pipeline.build(config, settings.seed)
        w = self.world
        self.pool = {"farmer": [a for a in w.actors if a.kind == "farmer"],
                     "buffalo": [a for a in w.actors if a.kind == "buffalo"]}
        self.parked = {a.actor_id: (a.motion.x, a.motion.y, a.motion.heading)
                       for a in w.actors}
        cam = w.scenario.data["camera"]
        self.period = 1.0 / float(cam["rate"])
        self.steps_per_frame = max(1, round(self.period / w.dt))
        self._warm_seedlings()

    def _warm_seedlings(self) -> None:
        """Build every seedling tile shape once, in a fixed order, so that a tile looks the
        same whichever scene first brings it into view (the field draws a shape's layout
        when it is first used)."""
        field = self.world.field
        for i in range(field.tile_count):
            for level in (field.RIBBONS, field.COARSE, field.DETAILED):
                field._shape(field._sizes[i], level, int(field._proto[i]))

    # --- one scene ------------------------------------------------------------------
    def _place(self, scene: Scene, rng: np.random.Generator) -> dict[int, int]:
        """Pose the scene's actors; returns actor id → trial index."""
        from paddysim.world import buffalo, farmer
        from paddysim.world.motion import Motion

        w, targets = self.world, self.settings.targets
        order = {kind: [actors[k] for k in rng.permutation(len(actors))]
                 for kind, actors in self.pool.items()}
        used: dict[int, int] = {}
        for n in scene.trials:
            t = self.trials[n]
            target = targets[t.target]
            actor = order[target.kind].pop(0)
            x, y = w.to_field([t.x, t.y])
            heading = w.start_yaw + t.heading
            if target.moving:
                goal = (x + 100.0 * math.cos(heading), y + 100.0 * math.sin(heading))
                steps = [("walk_to", goal, target.speed)]
            else:
                steps = [("hold", target.posture, 1e9)]
            motion = Motion(float(x), float(y), float(heading), steps,
                            stream(self.settings.seed, f"area-motion-{n}"),
                            posture=target.posture)
            motion.speed = target.speed
            motion.distance_walked = t.phase
            actor.motion = motion
            if actor.kind == "farmer":
                stride = 0.34 * actor.looks.height
                actor.phase = t.phase / stride * math.pi
                actor.q = farmer.gait_angles(actor.phase) if target.posture == "walk" \
                    else farmer.POSTURES[target.posture].copy()
            else:
                actor.phase = t.phase / (0.9 * actor.looks.shoulder) * math.pi
                actor.q = buffalo.POSTURES[target.posture].copy()
            used[actor.actor_id] = n
        for kind, rest in order.items():
            for actor in rest:
                x, y, heading = self.parked[actor.actor_id]
                actor.motion = Motion(x, y, heading, [], stream(0, "parked"))
                actor.q = (farmer.POSTURES if kind == "farmer" else buffalo.POSTURES)[
                    "stand"].copy()
        return used

    def _reset_perception(self, scene: Scene) -> None:
        from paddysim.loop.oracle import OracleDetector
        from paddysim.sensors.ego_motion import EgoMotion
        from perception.tracking.registry import build_tracker

        pp, cfg = self.pipeline, self.config
        tracker = build_tracker(cfg["tracker"]["kind"], cfg["tracker"])
        pp.stack.tracker = pp.tracker = tracker
        if pp.ego_motion is not None:
            pp.ego_motion = EgoMotion()
        if pp.oracle is not None:
            pp.oracle = OracleDetector(pp.oracle.config,
                                       stream(self.settings.seed, f"oracle-{scene.index}"))

    def run(self, scene: Scene) -> tuple[list[TrialResult], int]:
        """Render, perceive and score one scene; also returns how many of its frames had
        two targets' amodal boxes overlapping (the plan's promise is none)."""
        from paddysim.sensors import groundtruth
        from perception.boxes import iou_xyxy

        rng = stream(self.settings.seed, f"area-scene-{scene.index}")
        w = self.world
        w.t = float(rng.uniform(0.0, 600.0))  # where the camera's jitter is
        used = self._place(scene, rng)
        self._reset_perception(scene)
        # ground truth of the scene's actors only: the waiting ones are behind the camera
        index = {a.actor_id: k for k, a in enumerate(w.actors)}
        active = [w.actors[index[a]] for a in used]
        remap = np.full(len(w.actors) + 1, -1, np.int32)  # world actor index → active's
        for k, a in enumerate(used):
            remap[index[a]] = k
        lut = remap[w.uid_to_actor]  # -1 (not an actor) reads remap[-1] = -1
        first: dict[int, dict] = {}
        confirm: dict[int, int] = {}
        overlapping = 0
        for f in range(self.settings.frames):
            if f:
                for _ in range(self.steps_per_frame):
                    w.step(0.0)
            frame = w.render()
            gts = [g for g in groundtruth.compute(frame, active, lut) if g.box is not None]
            out = self.pipeline(frame, gts)
            gt_boxes = np.array([g.box for g in gts], float).reshape(-1, 4)
            gt_cls = np.array([g.class_id for g in gts], int)
            amodal = np.array([g.amodal_box for g in gts if g.amodal_box is not None],
                              float).reshape(-1, 4)
            pairs = iou_xyxy(amodal, amodal)
            overlapping += bool(np.any(pairs[np.triu_indices(len(amodal), 1)] > 0))
            if f == 0:
                first = self._score_detections(frame, gts, gt_boxes, gt_cls, out.detections)
                for g in gts:
                    first.setdefault(g.actor_id, {})["visibility"] = g.visibility
            tracks = [t for t in out.tracks if t.box is not None]
            if tracks and len(gts):
                boxes = np.array([t.box for t in tracks], float).reshape(-1, 4)
                cls = np.array([-1 if getattr(t, "class_id", None) is None else t.class_id
                                for t in tracks], int)
                for r, _c in zip(*self._match(gt_boxes, gt_cls, boxes, cls), strict=True):
                    confirm.setdefault(gts[r].actor_id, f)
        results = []
        for actor_id, n in used.items():
            d = first.get(actor_id)
            results.append(TrialResult(
                trial=n, rendered=True, in_image=d is not None,
                detected=bool(d and d.get("iou") is not None),
                iou=None if not d else d.get("iou"),
                position_error_m=None if not d else d.get("error"),
                confirm_frame=confirm.get(actor_id),
                visibility=None if not d else d.get("visibility")))
        return results, overlapping

    def _match(self, gt_boxes: np.ndarray, gt_cls: np.ndarray, boxes: np.ndarray,
               cls: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """GT rows ↔ box columns matched at ``min_iou``, a pair of different classes never
        (a column of class -1, a tracker that keeps none, matches any)."""
        from perception.boxes import iou_xyxy
        from perception.metrics.matching import match_boxes

        iou = iou_xyxy(gt_boxes, boxes)
        same = (gt_cls[:, None] == cls[None, :]) | (cls[None, :] < 0)
        return match_boxes(np.where(same, iou, 0.0), self.settings.min_iou)

    def _score_detections(self, frame, gts: list, gt_boxes: np.ndarray, gt_cls: np.ndarray,
                          detections: np.ndarray) -> dict[int, dict]:
        from perception.boxes import iou_xyxy
        from perception.tracking import CameraModel
        from perception.tracking.ground_projection import ground_positions

        out: dict[int, dict] = {g.actor_id: {} for g in gts}
        dets = np.asarray(detections, float).reshape(-1, 6)
        if not len(gts) or not len(dets):
            return out
        rows, cols = self._match(gt_boxes, gt_cls, dets[:, :4], dets[:, 5].astype(int))
        if not len(rows):
            return out
        ground = ground_positions(CameraModel(frame.K, frame.world_from_camera),
                                  dets[cols, :4])
        ious = iou_xyxy(gt_boxes[rows], dets[cols, :4])
        for k, (r, c) in enumerate(zip(rows.tolist(), cols.tolist(), strict=True)):
            g = gts[r]
            err = float(np.hypot(*(ground[k] - np.asarray(g.ground_xy))))
            out[g.actor_id] = {"iou": float(ious[k, k]), "det": c,
                               "error": err if math.isfinite(err) else None}
        return out

    def close(self) -> None:
        self.pipeline.stack.tracker = None
        self.world.close()
