"""``paddysim/PaddyAvoid-v0``: drive a rice transplanter along its path past farmers and
water buffaloes, seeing them through ground truth, deep SORT's tracks, a perception error
model or the camera image."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from paddysim.envs import family
from paddysim.envs.action import ActionType, action_factory
from paddysim.envs.config import PEM, merge
from paddysim.envs.geometry import FRONT, REAR
from paddysim.envs.observation import ObservationType, observation_class, observation_factory
from paddysim.envs.randomize import jitter
from paddysim.envs.reward import (
    StepOutcome,
    in_contact,
    is_collision,
    is_contact_while_driving_away,
    is_contact_while_stopped,
    is_moving,
    is_near_miss,
    reward,
)
from paddysim.envs.step_aside import StepAside
from paddysim.loop import pipeline as perception_pipeline
from paddysim.scenario import Scenario, load_scenario
from paddysim.util.rng import stream
from paddysim.world.world import World
from perception.errors import InputError


def env_perception_config(user: dict | None) -> dict:
    """Pipeline settings for ``obs="tracks"``: the pipeline's defaults, with a noisy oracle
    detector when the shipped YOLO weights are missing, then the user's settings."""
    base = perception_pipeline.default_config()
    if not perception_pipeline.DEFAULT_WEIGHTS.is_file():
        base["detector"]["kind"] = "oracle"
        base["oracle"].update(box_noise=0.05, miss_rate=0.1, false_positives=0.05)
    return perception_pipeline.merge_config(user, base, "PaddyAvoid config", prefix="perception")


class PaddyAvoidEnv(gym.Env):
    """
    ## Description

    A 4-row riding rice transplanter follows its GPS path (pure pursuit) across a flooded
    paddy field while farmers and water buffaloes move in front of it, as a paddysim
    scenario scripts them. The agent sets the machine's target speed and a lateral offset
    from the path, at the camera rate (10 Hz by default), and must get ``goal_distance`` m
    along the path without hitting anyone. It may see the obstacles as the simulator knows
    them (``obs="ground_truth"``), as the paper's perception stack reports them (deep SORT's
    confirmed tracks, ``obs="tracks"``), as a perception error model fitted to that stack
    samples them (``obs="pem"``, no rendering) or as pixels (``obs="image"``), so the same
    policy can be scored with perfect and with real perception: the difference in collision
    rate is the *perception gap* (``paddysim eval-policy``).

    ## Action Space

    One class per kind in :mod:`paddysim.envs.action` (registry ``ACTIONS``).
    ``action="continuous"`` (default): ``Box([0, -L], [v_max, L], (2,), float32)`` — target
    speed (m/s) and lateral offset (m, + = left) of the path the controller follows
    (``L = max_lateral_offset``). ``action="continuous_normalized"``: the same command on
    ``Box(-1, 1, (2,), float32)`` for learners, mapped affinely: speed = (a0 + 1) / 2 x
    v_max, offset = a1 x L (``info`` keeps the physical ``speed``, m/s).
    ``action="discrete"``: ``Discrete(3)`` — 0 go (the
    scenario's cruise speed), 1 slow (``slow_fraction`` of it), 2 stop; no offset.
    The machine reaches a new speed with a 0.6 s lag and steers at most 0.8 rad/s.

    ## Observation Space

    One class per mode in :mod:`paddysim.envs.observation` (registry ``OBSERVATIONS``).
    ``"ground_truth"``, ``"tracks"`` and ``"pem"``: ``Dict(obstacles=Box(K, 11),
    machine=Box(3))``, float32, and with ``memory: true`` also ``memory=Box(5)`` (the
    blind-zone memory, :mod:`paddysim.envs.memory`). Each obstacle row, nearest first
    (absent rows all zero): present, person, water_buffalo, x ahead, y left (m, machine
    frame, origin under the rear axle), relative velocity vx, vy (m/s), image box x1, y1,
    x2, y2 (divided by the image size; zeros when out of view). ``machine``: speed (m/s),
    cross-track error (m), progress (0..1 of ``goal_distance``). Ground truth lists every
    actor (also outside the camera's view); tracks list deep SORT's confirmed tracks with a
    ground position, velocity estimated from their positions; pem lists the error model's
    tracks, read the same way. ``"image"``: the camera frame, ``Box(0, 255, (H, W, 3),
    uint8)`` with ``image_size = [W, H]`` (no ``memory``). With ``obs_layout="flat"`` a
    feature mode gives one ``Box`` (11 K + 3 [+ 5],) float32 instead of the dict: obstacles
    row by row, then machine, then memory (slices in :mod:`paddysim.envs.observation`).

    ## Rewards

    Per step: ``progress`` x metres gained along the path; ``near_miss`` x (1 - d /
    ``near_miss_distance``) per second while the bodies are closer than that;
    ``off_path`` x |cross-track error| per second; ``ttc`` x (1 - time to collision /
    ``ttc_horizon``) per second while the machine moves and something closes in within the
    horizon (training shaping, 0 by default); ``collision`` once on a collision
    (bodies within ``collision.safety_radius``, PyBullet closest points, while the
    machine drives towards the actor at ``collision.min_speed`` or more: a farmer who
    walks into a machine standing still is no collision but ``contact_while_stopped`` in
    ``info``). The near-miss term applies whatever the machine's speed (keep clear). No
    living cost and no bonus for ending, so ending an episode early never pays.

    ## Starting State

    The machine stands at the scenario's start (its pass and distance along it) at cruise
    speed. The actors start as the scenario says; with ``randomize.enabled`` (default) each
    start is jittered, walking speeds are scaled and each script is delayed, drawn from the
    episode's seed (see :mod:`paddysim.envs.randomize`). ``reset(seed=...)`` makes the
    episode reproducible: it seeds the world (GPS noise, wheel slip, looks, oracle noise).

    ## Episode End

    Terminated on a collision or when the machine has gone ``goal_distance`` m along the
    path (or reached its end). Truncated when ``time_limit`` s of simulated time have passed.

    ## Arguments

    ``gymnasium.make("paddysim/PaddyAvoid-v0", scenario="crossing_farmer", obs="tracks",
    render_mode="rgb_array", **config)`` — ``scenario`` a shipped name, a family or a file;
    ``obs`` ground_truth | tracks | image | pem; ``action`` continuous | discrete |
    continuous_normalized; ``obs_layout`` dict | flat;
    ``render_mode`` None or "rgb_array" (the camera frame);
    ``config`` a partial dict and/or keyword settings merged into
    :func:`paddysim.envs.default_config` (an unknown key is an error naming it).
    ``step_aside={"enabled": True}`` makes farmers step out of the machine's way.
    ``info`` carries:

    - ``min_distance`` (m): the gap between the machine's body and the nearest actor's
      (PyBullet closest points between their parts — wheels, hood, crossbar, float vs
      torso, limbs, head — 0 only on contact; exact within ``near_miss_distance`` + 1 m,
      a lower bound beyond);
    - ``speed`` (m/s) and ``moving`` (speed at ``collision.min_speed`` or more);
    - ``time_to_collision`` (s, inf when not closing);
    - ``collision``: a body within ``collision.safety_radius`` while the machine moves
      towards it (ends the episode, costs ``reward.collision``);
    - ``contact_while_stopped``: a body within ``collision.safety_radius`` of a machine
      slower than ``collision.min_speed`` — a person who walked into the stopped machine
      (or one it stopped against); no collision, the episode goes on, reported apart;
    - ``contact_while_driving_away``: a body behind the machine's middle within the
      safety radius while the machine moves — it set off, or drove on, with a person at
      or in its rear half (no collision by the rule above; the episode goes on);
    - ``contact``: any body within the safety radius (one of the three above);
    - ``near_miss``: a body closer than ``near_miss_distance`` while the machine moves,
      none touching it (closeness to a stopped machine is not the machine's near miss);
    - ``reached_goal``, ``tracks`` (deep SORT's output with obs "tracks", the error model's
      with "pem"), ``ground_truth`` (every actor's class, position, velocity and body
      gap ``distance``, m) and ``reward_parts``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, scenario: str | None = None, obs: str | None = None,
                 render_mode: str | None = None, config: dict | None = None,
                 **settings: Any) -> None:
        if scenario is not None:
            settings["scenario"] = scenario
        if obs is not None:
            settings["obs"] = obs
        self.config = cfg = merge(config, **settings)
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise InputError(f"PaddyAvoid: render_mode {render_mode!r} is not one of None, "
                             f"{', '.join(self.metadata['render_modes'])}")
        self.render_mode = render_mode
        self.obs_mode = cfg["obs"]
        kind = observation_class(self.obs_mode)
        self._family = family.parse(cfg["scenario"])
        base = family.base_scenario(cfg["scenario"]) if self._family else \
            load_scenario(cfg["scenario"])
        self._scenario = base.with_overrides(size=kind.camera_size(cfg),
                                             reflections=cfg["reflections"])
        data = self._scenario.data
        self.world_dt = float(data["time_step"])
        rate = cfg["policy_frequency"] or float(data["camera"]["rate"])
        self.substeps = max(1, round(1.0 / (rate * self.world_dt)))
        self.dt = self.substeps * self.world_dt
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.dt}
        self.cruise_speed = min(float(data["transplanter"]["speed"]), cfg["v_max"])
        self._renders = kind.renders or render_mode == "rgb_array"
        user_perception = dict(cfg["perception"] or {})
        # the PEM file of obs="pem" (None = the shipped one) and the checked pipeline
        # settings of obs="tracks": a bad key fails in every mode
        self.pem_file = PEM.settings["pem"].validate(user_perception.pop("pem", None),
                                                     "perception.pem", "PaddyAvoid config")
        self.perception_settings = env_perception_config(user_perception)
        self.world: World | None = None
        self.action_type: ActionType = action_factory(self, cfg)
        self.action_space = self.action_type.space()
        self.observation_type: ObservationType = observation_factory(self, cfg)
        self.observation_space = self.observation_type.space()
        self._delay = int(cfg["action_delay"])
        self._pending: list[tuple[float, float]] = []
        self._step_aside = StepAside(cfg["step_aside"]) if cfg["step_aside"]["enabled"] \
            else None
        self._frame = None

    @property
    def scenario(self) -> Scenario:
        """The scenario every episode starts from (before its per-episode draw)."""
        return self._scenario

    @property
    def perception(self):
        """The episode's perception pipeline of ``obs="tracks"``; None in other modes or
        before the first ``reset``."""
        return getattr(self.observation_type, "pipeline", None)

    # --- episode ----------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        world_seed = int(self.np_random.integers(0, 2**31 - 1))
        scenario = self._scenario.with_overrides(seed=world_seed)
        if self._family is not None:  # a fresh scenario from the family's split
            name, split = self._family
            drawn = family.draw(self.config["scenario"], family.split_seed(world_seed, split, name))
            data = scenario.data
            data["actors"] = drawn.data["actors"]
            scenario = Scenario(scenario.name, scenario.source, data)
        elif self.config["randomize"]["enabled"]:
            scenario = jitter(scenario, stream(world_seed, "env-randomize"),
                              self.config["randomize"])
        if self.world is not None:
            self.world.close()
        self.world = World(scenario, render=self._renders, use_egl=self._renders)
        self.observation_type.reset(world_seed)
        if self._step_aside is not None:
            self._step_aside.reset()
        self.t = 0.0
        # the commands in flight under action_delay: the machine holds its cruise speed
        self._pending = [(self.cruise_speed, 0.0)] * self._delay
        self.episode_seed = world_seed
        status = self.world.status()
        self._s0 = self._s = status.s
        obs, extra = self._observe(status)
        d = self._distances()
        return obs, self._info(status, d, False, extra)

    def step(self, action):
        assert self.world is not None, "call reset() before step()"
        world = self.world
        speed, offset = self.action_type.act(action)
        if self._delay:  # act on the command given action_delay steps ago
            self._pending.append((speed, offset))
            speed, offset = self._pending.pop(0)
        world.lateral_offset = offset
        for _ in range(self.substeps):
            world.step(speed)
        if self._step_aside is not None:
            self._step_aside.update(world)
        self.t += self.dt
        status = world.status()
        gained, self._s = status.s - self._s, status.s
        d = self._distances()
        d_min = float(d.min()) if len(d) else float("inf")
        ahead = self._ahead_of_middle()
        collision = is_collision(d, ahead, world.machine.state.speed, self.config)
        reached = self.progress_m() >= self.config["goal_distance"] or \
            world.follower.s >= world.path.length - 0.35
        terminated = collision or reached
        truncated = not terminated and self.t >= self.config["time_limit"] - 1e-9
        obs, extra = self._observe(status)
        info = self._info(status, d, collision, extra, ahead)
        r, parts = reward(StepOutcome(gained, d_min, status.cross_track, collision, self.dt,
                                      info["time_to_collision"], info["moving"]), self.config)
        info["reached_goal"] = bool(reached and not collision)
        info["reward_parts"] = parts
        return obs, r, terminated, truncated, info

    def progress_m(self) -> float:
        """Metres gained along the path since the episode's start."""
        return self._s - self._s0

    def _distances(self) -> np.ndarray:
        """The gap (m) between the machine's body and each actor's body: PyBullet closest
        points over their parts, 0 on contact, exact within the near-miss distance plus
        1 m; beyond, a lower bound (see :meth:`World.min_distances`)."""
        c = self.config
        near = max(c["collision"]["safety_radius"], c["reward"]["near_miss_distance"])
        return self.world.min_distances(query_radius=near + 1.0)

    def _ahead_of_middle(self) -> np.ndarray:
        """Each actor's distance (m) ahead of the machine's middle, along its heading."""
        st = self.world.machine.state
        c, s = math.cos(st.yaw), math.sin(st.yaw)
        mid = (FRONT + REAR) / 2
        return np.array([c * (a.motion.x - st.x) + s * (a.motion.y - st.y) - mid
                         for a in self.world.actors])

    def machine_velocity(self) -> np.ndarray:
        """The machine's velocity (2,) m/s in the field frame."""
        st = self.world.machine.state
        return np.array([st.speed * math.cos(st.yaw), st.speed * math.sin(st.yaw)])

    # --- observation and info ---------------------------------------------------------
    def _observe(self, status) -> tuple[Any, dict]:
        """The observation and what ``info`` reports of it (tracks, frame truth)."""
        ot = self.observation_type
        obs = ot.observe(status)
        self._frame = ot.frame
        return obs, {"tracks": ot.tracks, "frame_truth": ot.frame_truth}

    def _time_to_collision(self, d: np.ndarray) -> float:
        """Seconds until the nearest gap closes at the current closing speeds (inf when
        nothing closes in; 0 on contact)."""
        st = self.world.machine.state
        c, s = math.cos(st.yaw), math.sin(st.yaw)
        mid = (FRONT + REAR) / 2
        cx, cy = st.x + mid * c, st.y + mid * s
        vx, vy = st.speed * c, st.speed * s
        best = float("inf")
        for gap, actor in zip(d.tolist(), self.world.actors, strict=True):
            m = actor.motion
            px, py = m.x - cx, m.y - cy
            closing = -(px * (float(m.velocity[0]) - vx) + py * (float(m.velocity[1]) - vy)) \
                / max(math.hypot(px, py), 1e-6)
            if gap <= 0:
                best = 0.0
            elif closing > 1e-6:
                best = min(best, gap / closing)
        return best

    def _info(self, status, d: np.ndarray, collision: bool, extra: dict,
              ahead: np.ndarray | None = None) -> dict:
        world = self.world
        cfg = self.config
        ahead = self._ahead_of_middle() if ahead is None else ahead
        contact = bool(np.any(in_contact(d, cfg)))
        d_min = float(d.min()) if len(d) else float("inf")
        speed = float(world.machine.state.speed)
        boxes = {g.actor_id: g.visible_box for g in extra["frame_truth"] or []}
        truth = [{"actor_id": a.actor_id, "class_name": a.class_name,
                  "xy": (float(a.motion.x), float(a.motion.y)),
                  "velocity": (float(a.motion.velocity[0]), float(a.motion.velocity[1])),
                  "distance": float(dist), "visible_box": boxes.get(a.actor_id)}
                 for a, dist in zip(world.actors, d.tolist(), strict=True)]
        return {
            "t": self.t,
            "progress_m": self.progress_m(),
            "speed": speed,
            "moving": is_moving(speed, cfg),
            "cross_track": float(status.cross_track),
            "min_distance": d_min,
            "time_to_collision": self._time_to_collision(d),
            "collision": bool(collision),
            "contact_while_stopped": is_contact_while_stopped(d, speed, cfg),
            "contact_while_driving_away": is_contact_while_driving_away(d, ahead, speed, cfg),
            "contact": contact,
            "near_miss": is_near_miss(d_min, speed, contact, cfg),
            "reached_goal": False,
            "tracks": extra["tracks"],
            "ground_truth": truth,
            "reward_parts": {"progress": 0.0, "near_miss": 0.0, "off_path": 0.0,
                             "collision": 0.0, "ttc": 0.0},
        }

    # --- rendering ----------------------------------------------------------------------
    def render(self):
        if self.render_mode != "rgb_array" or self.world is None:
            return None
        if self._frame is None:
            self._frame = self.world.render()
        return self._frame.rgb

    def close(self) -> None:
        if self.world is not None:
            self.world.close()
            self.world = None
