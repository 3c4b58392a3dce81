"""MoreSensor: the paper's "more-sensor" target tasks, with MuJoCo's body inertia and velocity.

The observation becomes ``[obs, data.cinert.ravel(), data.cvel.ravel()]``: each body's inertia
in the frame of its centre of mass (10 numbers) and its spatial velocity there (6 numbers).
With the world body included, as in the paper, HalfCheetah-v5 goes from 17 to 145 dimensions,
Hopper-v5 from 11 to 91 and Walker2d-v5 from 17 to 145.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

_CINERT_SIZE = 10
_CVEL_SIZE = 6


class MoreSensor(
    gym.ObservationWrapper[np.ndarray, Any, np.ndarray], gym.utils.RecordConstructorArgs
):
    """Appends ``data.cinert`` and ``data.cvel`` of a MuJoCo env to its vector observation.

    Example:
        >>> env = MoreSensor(gym.make("Hopper-v5"))  # doctest: +SKIP
        >>> env.observation_space.shape  # doctest: +SKIP
        (91,)
    """

    def __init__(self, env: gym.Env[np.ndarray, Any], *, include_world_body: bool = True) -> None:
        """Wraps a MuJoCo env.

        Args:
            env: An env whose ``unwrapped.data`` is a ``mujoco.MjData`` and whose observation
                space is a rank-1 Box.
            include_world_body: Keep body 0 (the world, whose entries are constant); the
                paper's dimensions include it.

        Raises:
            TypeError: The env is not a MuJoCo env or include_world_body is not a bool.
            ValueError: The observation space is not a rank-1 Box.
        """
        if not isinstance(include_world_body, bool):
            raise TypeError(
                f"include_world_body: expected true or false, got {include_world_body!r}"
            )
        gym.utils.RecordConstructorArgs.__init__(self, include_world_body=include_world_body)
        gym.ObservationWrapper.__init__(self, env)
        data: Any = getattr(env.unwrapped, "data", None)
        if not (hasattr(data, "cinert") and hasattr(data, "cvel")):
            raise TypeError(
                f"MoreSensor: expected a MuJoCo env (unwrapped.data with cinert and cvel), "
                f"got {env.unwrapped!r}"
            )
        space = env.observation_space
        if not isinstance(space, spaces.Box) or len(space.shape) != 1:
            raise ValueError(f"MoreSensor: expected a rank-1 Box observation space, got {space}")
        self._first_body = 0 if include_world_body else 1
        bodies = data.cinert.shape[0] - self._first_body
        extra = bodies * (_CINERT_SIZE + _CVEL_SIZE)
        self.observation_space = spaces.Box(
            low=np.concatenate([space.low, np.full(extra, -np.inf)]),
            high=np.concatenate([space.high, np.full(extra, np.inf)]),
            dtype=np.float64,
        )

    def observation(self, observation: np.ndarray) -> np.ndarray:
        """The env's observation followed by the inertia and velocity of every body."""
        mujoco_env: Any = self.env.unwrapped
        data = mujoco_env.data
        first = self._first_body
        return np.concatenate(
            [
                np.asarray(observation, dtype=np.float64).ravel(),
                data.cinert[first:].ravel(),
                data.cvel[first:].ravel(),
            ]
        )
