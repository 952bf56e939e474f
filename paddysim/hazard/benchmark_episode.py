"""One benchmark episode: a hazard case's scenario in the avoidance env, the policy in the
loop, perception delivered late (:mod:`paddysim.envs.latency`), and what the benchmark
scores of it. :func:`run_episode_spec` is the work unit every backend runs; it never raises
(a failure is a row with ``status`` ``failed``).

What an episode row holds (distances in m, times in s of simulated time):

- the env's outcomes as :mod:`paddysim.envs.evaluate` defines them: ``collision``,
  ``contact_while_stopped``, ``contact_while_driving_away``, ``contact``, ``near_miss``,
  ``reached_goal``, ``truncated``, ``time_s``, ``min_distance_m`` (the least gap between
  the bodies over the episode) and ``min_distance_moving_m``;
- ``critical_actor``: the actor that came closest (least body gap); the detection figures
  are about it;
- ``first_detection_range_m``: its range (from the middle of the machine's front to its
  centre) at the first step the policy's observation holds an obstacle row on it: a row
  whose position lies within ``1 m + 10 %`` of the range of where the actor was when that
  row's frame was taken (nearest actor wins when two are close); ``first_detection_t_s``
  the time of that step; ``stack_first_detection_range_m`` the same on the undelayed rows
  (what the stack had, before latency). With ``obs=ground_truth`` every actor is known
  from the first step, so the range is the range at the start;
- ``time_to_track_s``: from the first step its body showed in the camera frame (a visible
  box in the frame's ground truth, rendered modes only) to that first detection, None
  without rendering;
- ``stop_time_s``: time the machine stood still (slower than ``collision.min_speed``);
  ``free_time_s``: the time the same case takes with its actors removed, the same seed
  and ``always_go`` on ground truth (the path's turns and the machine's dynamics as they
  are, nothing in the way); ``time_lost_s``: ``time_s`` minus it (episodes that reached
  the goal; None otherwise);
- ``visible_frames`` / ``detected_frames`` / ``recall`` (rendered modes): over every
  actor, the frames in which its body showed in the camera frame, those of them in which
  the stack's undelayed rows had a row on it (the gate above), and their ratio (None
  when nothing showed); ``condition``: the case's scene condition
  (:func:`paddysim.hazard.benchmark_cases.case_condition`), for the by-condition table;
- ``thumbnail``: the file (under the spec's ``thumbnails`` folder) of the critical
  moment: the last frame in which the critical actor showed at or before its closest
  approach, its ground-truth box yellow, the stack's tracks white with their ids
  (rendered modes, when the spec names a folder; None otherwise);
- ``perception_ms_median``: the median wall time per frame of detect + encode + track in
  this episode (None without a stack); ``latency_s`` / ``rate_hz``: the delivery used.
"""

from __future__ import annotations

import math
import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from paddysim.envs.geometry import FRONT

GATE_M, GATE_SHARE = 1.0, 0.10  # a row matches an actor within 1 m + 10 % of its range


@dataclass(frozen=True)
class EpisodeSpec:
    """One work item: case ``case`` (scenario file ``scenario``) with env seed ``seed``.

    ``config``: the checked env config (its ``scenario`` and ``obs`` are set from here);
    ``policy``: a baseline name or a ``policy.zip`` path; ``latency_s`` / ``rate_hz``: the
    delivery of perception (:class:`paddysim.envs.latency.PerceptionLatency`);
    ``condition``: the case's scene condition; ``thumbnails``: the folder the critical
    moment's JPEG goes to (None: none is written)."""

    case: str
    scenario: str
    kind: str
    seed: int
    obs: str
    policy: str
    config: dict = field(default_factory=dict)
    latency_s: float = 0.0
    rate_hz: float | None = None
    condition: str = "noon"
    thumbnails: str | None = None

    @property
    def key(self) -> str:
        """The episode's key in episodes.jsonl: case and seed."""
        return f"{self.case}/seed{self.seed}"

    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> EpisodeSpec:
        return cls(**data)


def _round(v: float | None, digits: int = 3) -> float | None:
    return None if v is None or not math.isfinite(v) else round(float(v), digits)


def match_rows(rows: np.ndarray, actors_xy: np.ndarray) -> set[int]:
    """Indices of the actors (M, 2: ahead, left in the machine frame, m) that some
    obstacle row (K, 11; present rows only count) lies on: each row goes to its nearest
    actor when within ``GATE_M + GATE_SHARE * range`` of it."""
    hit: set[int] = set()
    if not len(actors_xy):
        return hit
    for row in rows:
        if row[0] < 0.5:
            continue
        d = np.hypot(actors_xy[:, 0] - row[3], actors_xy[:, 1] - row[4])
        i = int(np.argmin(d))
        reach = math.hypot(actors_xy[i, 0] - FRONT, actors_xy[i, 1])
        if d[i] <= GATE_M + GATE_SHARE * reach:
            hit.add(i)
    return hit


def _machine_frame(info: dict, state) -> np.ndarray:
    """Every actor's centre (M, 2) in the machine frame (ahead, left; m)."""
    c, s = math.cos(state.yaw), math.sin(state.yaw)
    out = [(c * (a["xy"][0] - state.x) + s * (a["xy"][1] - state.y),
            -s * (a["xy"][0] - state.x) + c * (a["xy"][1] - state.y))
           for a in info["ground_truth"]]
    return np.array(out, float).reshape(-1, 2)


@dataclass
class Snapshot:
    """A rendered frame kept for the critical moment: its time (s), the frame (H, W, 3)
    uint8 RGB, one actor's visible ground-truth box and the stack's tracks then
    (``(id, box)`` pairs; boxes x1, y1, x2, y2 px)."""

    t: float
    rgb: np.ndarray
    box: np.ndarray
    tracks: list


class EpisodeRecorder:
    """Per-step bookkeeping of one episode (see the module docstring for the figures)."""

    def __init__(self, n_actors: int, min_speed: float, dt: float) -> None:
        self.n, self.min_speed, self.dt = n_actors, min_speed, dt
        self.positions: list[np.ndarray] = []  # per step: actors in the machine frame
        self.gaps = np.full(n_actors, np.inf)
        self.first_seen = [None] * n_actors  # (t, range) the policy first had a row on it
        self.first_stack = [None] * n_actors  # the same on the undelayed rows
        self.first_visible: list[float | None] = [None] * n_actors
        self.visible_frames = 0
        self.detected_frames = 0
        self.last_visible: list[Snapshot | None] = [None] * n_actors
        self.at_closest: list[Snapshot | None] = [None] * n_actors
        self.stop_time = 0.0

    def update(self, k: int, obs: dict, info: dict, state, view=None) -> None:
        """Record env step ``k``; ``view``: the env's observation type (its ``frame`` and
        ``tracks`` of this step, rendered modes) or None."""
        pos = self.positions
        pos.append(_machine_frame(info, state))
        here = pos[-1]
        t = float(info["t"])
        ranges = np.hypot(here[:, 0] - FRONT, here[:, 1])
        late = info.get("latency") or {}
        fresh = late.get("fresh_obstacles")
        stack_hits = match_rows(obs["obstacles"] if fresh is None else fresh, here)
        frame = getattr(view, "frame", None)
        tracks = None  # the stack's (id, box) pairs, made once a step when a snapshot needs them
        for i, a in enumerate(info["ground_truth"]):
            box = a.get("visible_box")
            if box is not None:
                if self.first_visible[i] is None:
                    self.first_visible[i] = t
                self.visible_frames += 1
                self.detected_frames += i in stack_hits
                if frame is not None:
                    if tracks is None:
                        tracks = [(tr.track_id, np.asarray(tr.box, float))
                                  for tr in getattr(view, "tracks", None) or []]
                    self.last_visible[i] = Snapshot(t, frame.rgb, np.asarray(box, float),
                                                    tracks)
            if a["distance"] < self.gaps[i]:
                self.gaps[i] = a["distance"]
                self.at_closest[i] = self.last_visible[i]
        if k > 0 and not info["moving"]:
            self.stop_time += self.dt
        source = late.get("source_step", k)
        if source is not None:
            for i in match_rows(obs["obstacles"], pos[source]):
                if self.first_seen[i] is None:
                    self.first_seen[i] = (t, float(ranges[i]))
        for i in stack_hits:
            if self.first_stack[i] is None:
                self.first_stack[i] = (t, float(ranges[i]))

    def critical(self) -> int | None:
        """Index of the actor that came closest (None without actors)."""
        return int(np.argmin(self.gaps)) if self.n else None

    def figures(self, renders: bool) -> dict:
        recall = {"visible_frames": self.visible_frames if renders else None,
                  "detected_frames": self.detected_frames if renders else None,
                  "recall": _round(self.detected_frames / self.visible_frames, 4)
                  if renders and self.visible_frames else None}
        if not self.n:
            return {"critical_actor": None, "first_detection_range_m": None,
                    "first_detection_t_s": None, "stack_first_detection_range_m": None,
                    "time_to_track_s": None, "detected": None, **recall}
        i = self.critical()
        seen, stack = self.first_seen[i], self.first_stack[i]
        visible = self.first_visible[i]
        ttt = None
        if renders and seen is not None and visible is not None:
            ttt = max(0.0, seen[0] - visible)
        return {"critical_actor": i + 1,
                "first_detection_range_m": _round(seen[1]) if seen else None,
                "first_detection_t_s": _round(seen[0]) if seen else None,
                "stack_first_detection_range_m": _round(stack[1]) if stack else None,
                "time_to_track_s": _round(ttt), "detected": seen is not None, **recall}

    def write_thumbnail(self, folder: str | None, spec: EpisodeSpec) -> str | None:
        """The critical moment's JPEG written into ``folder``; its file name (None when
        there is no folder or the critical actor never showed)."""
        i = self.critical()
        snap = None if i is None or folder is None else self.at_closest[i]
        if snap is None:
            return None
        from paddysim.report import images
        from perception.fileio import write_bytes_atomic

        gap = float(self.gaps[i])
        label = f"{spec.case} seed {spec.seed}: t {snap.t:.1f} s, closest gap {gap:.2f} m"
        thumb = images.thumbnail(snap.rgb, snap.box, np.zeros((0, 4)), snap.tracks, label)
        name = f"{spec.case}-seed{spec.seed}.jpg"
        path = Path(folder) / name
        path.parent.mkdir(parents=True, exist_ok=True)
        write_bytes_atomic(path, images.jpeg_bytes(thumb))
        return name


def make_policy(name: str, env):
    """A baseline by name or a trained ``policy.zip`` for ``env``."""
    from paddysim.envs import policies

    if name.endswith(".zip"):
        from paddysim.rl.saved import SavedPolicy

        return SavedPolicy(env, name)
    return policies.make(name, env)


def run_episode(spec: EpisodeSpec) -> dict:
    """Run the episode of ``spec``; its row (raises on a failure)."""
    from paddysim.envs.evaluate import _metres
    from paddysim.envs.latency import PerceptionLatency
    from paddysim.envs.paddy_avoid import PaddyAvoidEnv

    t0 = time.perf_counter()
    config = {**spec.config, "scenario": spec.scenario, "obs": spec.obs}
    base = PaddyAvoidEnv(config=config)
    env = PerceptionLatency(base, spec.latency_s, spec.rate_hz)
    try:
        policy = make_policy(spec.policy, env)
        obs, info = env.reset(seed=spec.seed)
        from paddysim.sweep.worker import pin_threads

        pin_threads()  # the first reset may have loaded torch
        policy.reset()
        cfg = base.config
        rec = EpisodeRecorder(len(base.world.actors), cfg["collision"]["min_speed"], base.dt)
        view = base.observation_type if base.observation_type.renders else None
        rec.update(0, obs, info, base.world.machine.state, view)
        d_min = info["min_distance"]
        d_moving = info["min_distance"] if info["moving"] else math.inf
        flags = {k: bool(info.get(k, False)) for k in
                 ("contact_while_stopped", "contact_while_driving_away", "contact")}
        near = bool(info["near_miss"])
        timings = [info["latency"]["perception_ms"]]
        steps = 0
        while True:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            steps += 1
            rec.update(steps, obs, info, base.world.machine.state, view)
            d_min = min(d_min, info["min_distance"])
            if info["moving"]:
                d_moving = min(d_moving, info["min_distance"])
            for k in flags:
                flags[k] |= bool(info.get(k, False))
            near |= bool(info["near_miss"])
            timings.append(info["latency"]["perception_ms"])
            if terminated or truncated:
                break
        collision = bool(info["collision"])
        nominal = free_drive_time(spec)
        measured = [t for t in timings if t is not None]
        row = {
            "key": spec.key, "case": spec.case, "kind": spec.kind, "seed": spec.seed,
            "status": "ok", "error": "",
            "collision": collision, "reached_goal": bool(info["reached_goal"]),
            "truncated": bool(truncated), "time_s": round(float(info["t"]), 3),
            "free_time_s": round(nominal, 3),
            "time_lost_s": round(float(info["t"]) - nominal, 3) if info["reached_goal"]
            else None,
            "stop_time_s": round(rec.stop_time, 3),
            "stopped": rec.stop_time > 0,
            "min_distance_m": _metres(d_min), "min_distance_moving_m": _metres(d_moving),
            "contact_while_stopped": flags["contact_while_stopped"],
            "contact_while_driving_away": flags["contact_while_driving_away"],
            "contact": flags["contact"] or collision,
            "near_miss": bool(near and not collision),
            **rec.figures(base.observation_type.renders),
            "condition": spec.condition,
            "thumbnail": rec.write_thumbnail(spec.thumbnails, spec),
            "perception_ms_median": _round(float(np.median(measured)), 2) if measured
            else None,
            "latency_s": spec.latency_s, "rate_hz": spec.rate_hz,
            "steps": steps, "wall_s": round(time.perf_counter() - t0, 3),
        }
        return row
    finally:
        env.close()


def free_drive_time(spec: EpisodeSpec) -> float:
    """Simulated s the case takes with no actor: ``always_go`` on ground truth, the same
    seed and env settings (no rendering; about a second of wall time)."""
    import tempfile
    from pathlib import Path

    from paddysim.envs import policies
    from paddysim.envs.paddy_avoid import PaddyAvoidEnv
    from paddysim.scenario import load_scenario

    scenario = load_scenario(spec.scenario)
    scenario.data["actors"] = []
    with tempfile.TemporaryDirectory(prefix="paddysim-bench-") as tmp:
        path = Path(tmp) / f"{scenario.name}.yaml"
        path.write_text(scenario.to_yaml(), encoding="utf-8")
        env = PaddyAvoidEnv(config={**spec.config, "scenario": str(path),
                                    "obs": "ground_truth", "perception": None})
        try:
            policy = policies.make("always_go", env)
            obs, info = env.reset(seed=spec.seed)
            while True:
                obs, _, terminated, truncated, info = env.step(policy(obs))
                if terminated or truncated:
                    return float(info["t"])
        finally:
            env.close()


def failed_row(spec: EpisodeSpec, error: str, wall_s: float = 0.0) -> dict:
    """The row of an episode that did not finish (retried on the next run)."""
    return {"key": spec.key, "case": spec.case, "kind": spec.kind, "seed": spec.seed,
            "status": "failed", "error": " ".join(str(error).split())[:600],
            "wall_s": round(wall_s, 3)}


def run_episode_spec(spec: EpisodeSpec | dict) -> dict:
    """The work unit of every backend: one episode's row; never raises (a failure is a
    failed row with the error's last lines)."""
    t0 = time.perf_counter()
    spec = EpisodeSpec.from_json(spec) if isinstance(spec, dict) else spec
    try:
        from paddysim.sweep.worker import pin_threads

        pin_threads()
        return run_episode(spec)
    except BaseException as err:  # noqa: BLE001 - an episode's failure is data
        if isinstance(err, KeyboardInterrupt):
            raise
        tail = traceback.format_exc().strip().splitlines()[-3:]
        return failed_row(spec, f"{type(err).__name__}: {err} | {' '.join(tail)}",
                          time.perf_counter() - t0)
