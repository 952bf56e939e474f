"""Farmers who step out of the machine's way (``step_aside.enabled``).

Scenario actors follow their scripts and react to nothing by default. With this option, a
farmer in the machine's corridor less than ``trigger_distance`` m ahead of its front gets
two steps inserted before the rest of the script: walk ``clearance`` m beyond the
machine's side (the side the farmer is already on), then stand there until the machine
has gone past; then the script carries on. Buffaloes do not step aside.
"""

from __future__ import annotations

import numpy as np

from paddysim.envs.geometry import FRONT, HALF_WIDTH, REAR, to_field, to_machine

_WAIT = 1e9  # s: "until released"


class StepAside:
    def __init__(self, cfg: dict) -> None:
        self.trigger = float(cfg["trigger_distance"])
        self.clearance = float(cfg["clearance"])
        self.speed = float(cfg["speed"])
        self._waiting: dict[int, int] = {}  # actor id → index of its inserted hold step

    def reset(self) -> None:
        self._waiting.clear()

    def update(self, world) -> None:
        st = world.machine.state
        for actor in world.actors:
            if actor.kind != "farmer":
                continue
            motion = actor.motion
            ahead, left = to_machine(motion.xy, st.xy, st.yaw)[0]
            hold = self._waiting.get(actor.actor_id)
            if hold is not None:
                if ahead < REAR - actor.radius:  # the machine has gone past: carry on
                    motion.steps[hold] = ("hold", "stand", 0.0)
                    del self._waiting[actor.actor_id]
                continue
            lane = HALF_WIDTH + actor.radius + 0.2
            if abs(left) < lane and REAR < ahead < FRONT + self.trigger + actor.radius:
                side = 1.0 if left >= 0 else -1.0
                goal = to_field((ahead, side * (HALF_WIDTH + self.clearance)), st.xy, st.yaw)
                i = min(motion.step_index, len(motion.steps))
                motion.steps[i:i] = [("walk_to", np.asarray(goal), self.speed),
                                     ("hold", "stand", _WAIT)]
                self._waiting[actor.actor_id] = i + 1
