"""The latency wrapper delivers the obstacle rows of the right earlier step."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from paddysim.envs.latency import PerceptionLatency, delivered_step, frame_steps
from perception.errors import InputError


class Counter(gym.Env):
    """Step k's obstacles hold k + 1 in every cell; ``machine`` holds k (10 Hz)."""

    dt = 0.1
    observation_space = spaces.Dict({"obstacles": spaces.Box(0, 1e3, (2, 11)),
                                     "machine": spaces.Box(0, 1e3, (3,))})
    action_space = spaces.Discrete(1)

    def _obs(self):
        return {"obstacles": np.full((2, 11), self.k + 1.0, np.float32),
                "machine": np.full(3, float(self.k), np.float32)}

    def reset(self, *, seed=None, options=None):
        self.k = 0
        return self._obs(), {}

    def step(self, action):
        self.k += 1
        return self._obs(), 0.0, False, False, {}


def _delivered(env, steps: int) -> list[float]:
    obs, info = env.reset()
    seen = [float(obs["obstacles"][0, 0])]
    for _ in range(steps):
        obs, *_, info = env.step(0)
        seen.append(float(obs["obstacles"][0, 0]))
        assert obs["machine"][0] == len(seen) - 1  # the machine's own state stays current
    return seen


def test_a_latency_is_rounded_up_to_whole_steps():
    env = PerceptionLatency(Counter(), latency_s=0.17)
    assert env.delay_steps == 2
    # step k shows step k - 2's rows (value k - 1); nothing before the first arrives
    assert _delivered(env, 5) == [0.0, 0.0, 1.0, 2.0, 3.0, 4.0]


def test_no_latency_passes_through():
    assert _delivered(PerceptionLatency(Counter()), 3) == [1.0, 2.0, 3.0, 4.0]


def test_a_rate_and_a_latency():
    # 6 Hz on a 10 Hz env takes steps 0, 1, 3, 5, 6, 8, 10 (the last step at or before
    # each m / 6 s); each result arrives 0.17 s after its frame
    assert frame_steps(0.1, 6.0, 11) == [0, 1, 3, 5, 6, 8, 10]
    want = [None, None, 0, 1, 1, 3, 3, 5, 6, 6, 8]
    assert [delivered_step(k, 0.1, 0.17, 6.0) for k in range(11)] == want
    seen = _delivered(PerceptionLatency(Counter(), latency_s=0.17, rate_hz=6.0), 10)
    assert seen == [0.0 if j is None else j + 1.0 for j in want]


def test_reset_forgets_the_last_episode():
    env = PerceptionLatency(Counter(), latency_s=0.1)
    _delivered(env, 4)
    assert _delivered(env, 2) == [0.0, 1.0, 2.0]


@pytest.mark.parametrize("latency, rate", [(-0.1, None), (float("nan"), None), (0.1, 0.0),
                                           (0.1, float("inf"))])
def test_bad_latency_or_rate_is_refused(latency, rate):
    with pytest.raises(InputError):
        PerceptionLatency(Counter(), latency_s=latency, rate_hz=rate)


def test_on_the_avoidance_env_the_rows_are_those_of_two_steps_before():
    from paddysim.envs.paddy_avoid import PaddyAvoidEnv

    env = PerceptionLatency(PaddyAvoidEnv(scenario="crossing_farmer"), latency_s=0.2)
    try:
        obs, info = env.reset(seed=3)
        fresh = [info["latency"]["fresh_obstacles"]]
        assert not obs["obstacles"].any()
        for k in range(1, 8):
            obs, *_, info = env.step(np.array([0.7, 0.0], np.float32))
            fresh.append(info["latency"]["fresh_obstacles"])
            if k >= 2:
                assert info["latency"]["source_step"] == k - 2
                np.testing.assert_array_equal(obs["obstacles"], fresh[k - 2])
                assert info["latency"]["age_s"] == pytest.approx(0.2)
        assert not np.array_equal(fresh[0], fresh[-1])  # the farmer moved meanwhile
    finally:
        env.close()
