"""BrokenSensor: the paper's "broken-sensor" target tasks: lose some entries, stack past frames.

As 3DBallHard does to 3DBall: the chosen entries (the ball's velocity) are dropped from the
vector observation, and the last ``num_stack`` observations are concatenated, oldest first.
A new episode starts with zeros in the older slots, as ML-Agents' ``StackingSensor`` does.
Stacking works on any Box observation along its last axis, so an (H, W, C) image stacked k
times is an (H, W, k * C) image (the wrapper name ``stack_frames`` in env specs).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class BrokenSensor(gym.Wrapper[np.ndarray, Any, np.ndarray, Any], gym.utils.RecordConstructorArgs):
    """Drops observation entries, then stacks the last ``num_stack`` observations.

    Example:
        >>> env = BrokenSensor(gym.make("CartPole-v1"), drop=[1, 3], num_stack=4)
        >>> env.observation_space.shape
        (8,)
    """

    def __init__(
        self,
        env: gym.Env[np.ndarray, Any],
        *,
        drop: Sequence[int] = (),
        num_stack: int = 1,
    ) -> None:
        """Wraps an env with a Box observation space.

        Args:
            env: The env; with ``drop``, its observation space must be a rank-1 Box.
            drop: Indices of the entries to remove (negative indices count from the end).
            num_stack: How many observations to concatenate, the newest last.

        Raises:
            ValueError: An argument is out of range or the observation space does not fit.
        """
        drop = list(drop)
        gym.utils.RecordConstructorArgs.__init__(self, drop=drop, num_stack=num_stack)
        gym.Wrapper.__init__(self, env)
        if not isinstance(num_stack, int) or isinstance(num_stack, bool) or num_stack < 1:
            raise ValueError(f"num_stack: expected an integer >= 1, got {num_stack!r}")
        space = env.observation_space
        if not isinstance(space, spaces.Box) or not space.shape:
            raise ValueError(f"BrokenSensor: expected a Box observation space, got {space}")
        self._keep = self._kept_entries(space, drop)
        low = space.low if self._keep is None else space.low[self._keep]
        high = space.high if self._keep is None else space.high[self._keep]
        # Zeros fill the stack at the start of an episode, so 0 must lie within the bounds.
        low, high = np.minimum(low, 0), np.maximum(high, 0)
        self.observation_space = spaces.Box(
            low=np.concatenate([low] * num_stack, axis=-1),
            high=np.concatenate([high] * num_stack, axis=-1),
            dtype=space.dtype,
        )
        self._stack = np.zeros(self.observation_space.shape, dtype=space.dtype)
        self._frame_size = low.shape[-1]

    @staticmethod
    def _kept_entries(space: spaces.Box, drop: list[int]) -> np.ndarray | None:
        if not drop:
            return None
        if len(space.shape) != 1:
            raise ValueError(f"drop: expected a rank-1 Box observation space, got {space}")
        size = space.shape[0]
        if any(not isinstance(i, int) or isinstance(i, bool) for i in drop):
            raise ValueError(f"drop: expected integer indices, got {drop!r}")
        bad = [i for i in drop if not -size <= i < size]
        if bad:
            raise ValueError(
                f"drop: expected indices in [{-size}, {size}) for an observation of {size} "
                f"entries, got {drop!r}"
            )
        dropped = {i % size for i in drop}
        if len(dropped) != len(drop):
            raise ValueError(f"drop: expected distinct indices, got {drop!r}")
        if len(dropped) == size:
            raise ValueError(
                f"drop: expected to keep at least one of the {size} entries, got {drop!r}"
            )
        return np.array([i for i in range(size) if i not in dropped], dtype=np.int64)

    def _push(self, observation: np.ndarray) -> np.ndarray:
        frame = np.asarray(observation)
        if self._keep is not None:
            frame = frame[self._keep]
        size = self._frame_size
        self._stack[..., :-size] = self._stack[..., size:]
        self._stack[..., -size:] = frame
        return self._stack.copy()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Resets the env and the stack (zeros, then the first observation)."""
        observation, info = self.env.reset(seed=seed, options=options)
        self._stack[...] = 0
        return self._push(observation), info

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Steps the env and pushes its observation onto the stack."""
        observation, reward, terminated, truncated, info = self.env.step(action)
        return self._push(observation), reward, terminated, truncated, info
