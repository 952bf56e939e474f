"""Action kinds of PaddyAvoid (env setting ``action``), one class each, built by type.

As in highway-env, the env holds one :class:`ActionType` made by
:func:`action_factory` from its config; the type gives the action space (``space()``) and
turns each agent action into the command the machine follows (``act(action)``: target
speed in m/s, lateral offset of the followed path in m, + = left). The env applies
``action_delay`` and the world's speed lag to that command, whatever the kind.

- ``continuous``: ``Box([0, -L], [v_max, L], (2,), float32)``, L = ``max_lateral_offset``;
  an action outside the box is clipped to it.
- ``continuous_normalized``: ``Box(-1, 1, (2,), float32)``, the same command for a
  learner that expects a symmetric, normalised box: ``a`` maps affinely onto the physical
  box, speed = (a0 + 1) / 2 * v_max, offset = a1 * L (so -1, 0, 1 give the minimum, the
  middle and the maximum of each); an action outside [-1, 1] is clipped first.
- ``discrete``: ``Discrete(3)``: 0 go (the cruise speed), 1 slow (``slow_fraction`` of it),
  2 stop; no offset.

:data:`ACTIONS` is the registry (the settings schema takes its choices from it).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from paddysim.envs.registry import registered

DISCRETE_ACTIONS = ("go", "slow", "stop")


class ActionType:
    """One action kind of the env: its space and the command each action asks for."""

    name: ClassVar[str]

    def __init__(self, env, config: dict) -> None:
        """``env``: the PaddyAvoid env (its ``cruise_speed``, m/s, is set); ``config``: the
        env's checked config."""
        self.env, self.config = env, config

    def space(self) -> spaces.Space:
        """The gymnasium action space."""
        raise NotImplementedError

    def act(self, action: Any) -> tuple[float, float]:
        """(target speed m/s, lateral offset m) the machine is asked for by ``action``."""
        raise NotImplementedError


class ContinuousAction(ActionType):
    """``Box([0, -L], [v_max, L])``: target speed (m/s) and lateral offset (m), clipped."""

    name = "continuous"

    def __init__(self, env, config: dict) -> None:
        super().__init__(env, config)
        off = config["max_lateral_offset"]
        self._space = spaces.Box(np.array([0.0, -off], np.float32),
                                 np.array([config["v_max"], off], np.float32),
                                 dtype=np.float32)

    def space(self) -> spaces.Box:
        return self._space

    def act(self, action: Any) -> tuple[float, float]:
        a = np.clip(np.asarray(action, np.float64).reshape(2), self._space.low,
                    self._space.high)
        return float(a[0]), float(a[1])


class NormalizedContinuousAction(ContinuousAction):
    """``Box(-1, 1, (2,))`` mapped affinely onto :class:`ContinuousAction`'s physical box:
    -1 → its low, 1 → its high (speed 0..v_max m/s, offset -L..L m)."""

    name = "continuous_normalized"

    def __init__(self, env, config: dict) -> None:
        super().__init__(env, config)
        self.physical = self._space
        self._space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)

    def physical_command(self, action: Any) -> np.ndarray:
        """The physical (speed m/s, offset m) of a normalised ``action`` (2,), clipped to
        [-1, 1] first; float64 (2,)."""
        a = np.clip(np.asarray(action, np.float64).reshape(2), -1.0, 1.0)
        low = self.physical.low.astype(np.float64)
        high = self.physical.high.astype(np.float64)
        return low + (a + 1.0) * 0.5 * (high - low)

    def act(self, action: Any) -> tuple[float, float]:
        speed, offset = self.physical_command(action)
        return float(speed), float(offset)


class DiscreteAction(ActionType):
    """``Discrete(3)``: go (cruise speed), slow (``slow_fraction`` of it), stop; offset 0."""

    name = "discrete"

    def space(self) -> spaces.Discrete:
        return spaces.Discrete(len(DISCRETE_ACTIONS))

    def act(self, action: Any) -> tuple[float, float]:
        a = int(np.asarray(action).item())
        if not 0 <= a < len(DISCRETE_ACTIONS):
            raise ValueError(f"PaddyAvoid: action {a} is not in 0..2 (go, slow, stop)")
        cruise = self.env.cruise_speed
        return (cruise, cruise * self.config["slow_fraction"], 0.0)[a], 0.0


ACTIONS: dict[str, type[ActionType]] = {
    ContinuousAction.name: ContinuousAction,
    DiscreteAction.name: DiscreteAction,
    NormalizedContinuousAction.name: NormalizedContinuousAction,
}


def action_class(kind: str) -> type[ActionType]:
    """The registered class of action kind ``kind``; InputError naming the known ones."""
    return registered(ACTIONS, "action", kind)


def action_factory(env, config: dict) -> ActionType:
    """The action type of ``config["action"]`` for ``env``."""
    return action_class(config["action"])(env, config)
