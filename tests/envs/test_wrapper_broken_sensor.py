"""BrokenSensor: dropped observation entries and ML-Agents-style stacking."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from mlagents_modelreg.envs.wrappers import BrokenSensor

SEED = 3


class CounterEnv(gym.Env[np.ndarray, int]):
    """Observes [t, 10 t, 100 t, s] after t steps (s: a seeded draw); ends after 3 steps."""

    observation_space = spaces.Box(-1000.0, 1000.0, (4,), np.float32)
    action_space = spaces.Discrete(2)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._t = 0
        self._s = float(self.np_random.uniform())
        return self._obs(), {}

    def _obs(self) -> np.ndarray:
        return np.array([self._t, 10 * self._t, 100 * self._t, self._s], np.float32)

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self._t += 1
        return self._obs(), 1.0, self._t >= 3, False, {}


class ImageEnv(CounterEnv):
    """Observes a 2x3 image with one channel whose pixels equal the step count."""

    observation_space = spaces.Box(0, 255, (2, 3, 1), np.uint8)

    def _obs(self) -> np.ndarray:
        return np.full((2, 3, 1), self._t, np.uint8)


def test_drops_entries_and_stacks_oldest_first_with_zeros_at_the_start() -> None:
    env = BrokenSensor(CounterEnv(), drop=[1, -1], num_stack=3)
    assert env.observation_space.shape == (6,)
    obs, _ = env.reset(seed=SEED)
    np.testing.assert_array_equal(obs, [0, 0, 0, 0, 0, 0])
    obs, *_ = env.step(0)
    np.testing.assert_array_equal(obs, [0, 0, 0, 0, 1, 100])
    obs, *_ = env.step(0)
    obs, *_ = env.step(0)
    np.testing.assert_array_equal(obs, [1, 100, 2, 200, 3, 300])
    assert env.observation_space.contains(obs)


def test_reset_clears_the_stack() -> None:
    env = BrokenSensor(CounterEnv(), num_stack=2)
    env.reset(seed=SEED)
    env.step(0)
    obs, _ = env.reset()
    np.testing.assert_array_equal(obs[:4], 0)
    assert obs[7] == np.float32(env.unwrapped._s)


def test_only_dropping_keeps_one_frame() -> None:
    env = BrokenSensor(CounterEnv(), drop=[0])
    obs, _ = env.reset(seed=SEED)
    assert obs.shape == (3,) and env.observation_space.dtype == np.float32


def test_stacks_images_along_channels() -> None:
    env = BrokenSensor(ImageEnv(), num_stack=2)
    assert env.observation_space.shape == (2, 3, 2)
    env.reset(seed=SEED)
    obs, *_ = env.step(0)
    np.testing.assert_array_equal(obs[..., 0], 0)
    np.testing.assert_array_equal(obs[..., 1], 1)
    assert obs.dtype == np.uint8


def test_same_seed_same_observations() -> None:
    first = BrokenSensor(CounterEnv(), drop=[0], num_stack=2)
    second = BrokenSensor(CounterEnv(), drop=[0], num_stack=2)
    np.testing.assert_array_equal(first.reset(seed=SEED)[0], second.reset(seed=SEED)[0])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"num_stack": 0}, "^num_stack: expected an integer >= 1, got 0$"),
        ({"num_stack": 1.5}, "^num_stack: expected an integer >= 1, got 1.5$"),
        (
            {"drop": [4]},
            r"^drop: expected indices in \[-4, 4\) for an observation of 4 entries, got \[4\]$",
        ),
        ({"drop": [1, -3]}, r"^drop: expected distinct indices, got \[1, -3\]$"),
        (
            {"drop": [0, 1, 2, 3]},
            r"^drop: expected to keep at least one of the 4 entries, got \[0, 1, 2, 3\]$",
        ),
        ({"drop": ["a"]}, r"^drop: expected integer indices, got \['a'\]$"),
    ],
)
def test_bad_arguments_are_refused_quoting_them(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        BrokenSensor(CounterEnv(), **kwargs)


def test_dropping_needs_a_vector_observation() -> None:
    with pytest.raises(ValueError, match=r"drop: expected a rank-1 Box .*, got Box.*\(2, 3, 1\)"):
        BrokenSensor(ImageEnv(), drop=[0])
