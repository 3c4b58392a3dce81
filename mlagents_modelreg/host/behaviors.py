"""The environment interface the host serves: one or several behaviours, agents that come and go.

A :class:`MultiBehaviorEnv` is what a Unity build is to ML-Agents: at each step it reports, per
behaviour, the agents it has something to say about (their observations, rewards and episode
flags, under agent ids unique across behaviours), and it takes, per behaviour, one action for
each agent of its last report that is still running. An agent reported done (terminated or
truncated) gets no action and is not reported again; a new episode comes under a new id.

A gymnasium ``VectorEnv`` is served as a one-behaviour instance of it
(:class:`mlagents_modelreg.host.vector_behavior.VectorEnvBehavior`); PettingZoo parallel envs as
one behaviour per group of agents (:mod:`mlagents_modelreg.envs.pettingzoo_env`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from gymnasium import spaces

from mlagents_modelreg.host.errors import HostError

MAX_ID = 2**31 - 1
"""Agent and group ids are int32 in AgentInfoProto."""


@dataclass(frozen=True)
class BehaviorSpaces:
    """What every agent of one behaviour observes and does.

    Attributes:
        name: Behaviour name (the trainer sees ``<name>?team=0``).
        observation_space: One agent's observation space (a Box or a Tuple of Boxes).
        action_space: One agent's action space (Box, Discrete or MultiDiscrete).
        observation_names: Optional sensor names, one per observation.
    """

    name: str
    observation_space: spaces.Space
    action_space: spaces.Space
    observation_names: tuple[str, ...] = ()


class BehaviorStep(NamedTuple):
    """What one behaviour reports at one step, for n agents in a fixed order.

    Attributes:
        observations: Batched as a VectorEnv batches them: an array of shape (n, *shape), or a
            tuple of such arrays for a Tuple observation space.
        rewards: (n,) rewards since the agent's last report (0 for a new episode).
        terminated: (n,) the episode ended.
        truncated: (n,) the episode was interrupted (time limit).
        agent_ids: (n,) agent ids, unique across behaviours, new for every episode.
        group_ids: (n,) group (team) ids, 0 for no group; None means all 0.
    """

    observations: Any
    rewards: Any
    terminated: Any
    truncated: Any
    agent_ids: np.ndarray
    group_ids: np.ndarray | None = None


class MultiBehaviorEnv(ABC):
    """An environment of one or several behaviours, as the host serves it.

    Attributes:
        behaviors: The behaviours, in the order the trainer is told about them.
    """

    behaviors: tuple[BehaviorSpaces, ...]

    @abstractmethod
    def reset(self, *, seed: int | None = None) -> dict[str, BehaviorStep]:
        """Starts new episodes for every agent, under new ids.

        Args:
            seed: Seed of the first reset; None afterwards.

        Returns:
            Per behaviour name, its agents' first observations (rewards and flags zero).
        """

    @abstractmethod
    def step(self, actions: Mapping[str, np.ndarray]) -> dict[str, BehaviorStep]:
        """Advances by one decision.

        Args:
            actions: Per behaviour name, the batched actions (as ``batch_space`` of its action
                space batches them) of the agents of its last report that were neither
                terminated nor truncated, in that report's order. A behaviour without running
                agents may be missing.

        Returns:
            Per behaviour name, what it reports; a behaviour may be missing or report no agent.
        """

    def set_environment_parameters(self, parameters: Mapping[str, float]) -> bool:
        """Applies environment parameters (from ML-Agents' side channel) to later episodes.

        Args:
            parameters: Parameter values by name.

        Returns:
            Whether the env takes parameters; the default takes none and returns False.
        """
        return False

    def close(self) -> None:  # noqa: B027 - an optional hook
        """Releases the env's resources."""


class AgentIds:
    """Hands out agent ids: consecutive, never reused, shared by all behaviours of an env."""

    def __init__(self) -> None:
        """Starts at id 0."""
        self._next = 0

    def take(self, count: int) -> np.ndarray:
        """The next `count` ids.

        Args:
            count: How many.

        Returns:
            An int64 array of new ids.

        Raises:
            OverflowError: The ids would no longer fit ML-Agents' int32.
        """
        start = self._next
        self._next += count
        if self._next > MAX_ID:
            raise OverflowError(f"agent ids exhausted: {self._next} > {MAX_ID}")
        return np.arange(start, self._next, dtype=np.int64)


def per_agent(behavior: str, what: str, values: object, dtype: type, n: int) -> np.ndarray:
    """One value per reported agent, as an array; raises HostError naming what is wrong.

    Args:
        behavior: Behaviour name, for error messages.
        what: What the values are ("reward", "terminated", ...).
        values: What the env returned.
        dtype: Target dtype.
        n: Number of reported agents.

    Returns:
        An array of shape (n,).

    Raises:
        HostError: The values are not numeric or not n of them.
    """
    try:
        array: np.ndarray = np.asarray(values, dtype=dtype)
    except (TypeError, ValueError) as error:
        raise HostError(
            f"behaviour {behavior!r}: env.step's {what}: expected numbers, got a non-numeric "
            f"{type(values).__name__}"
        ) from error
    if array.shape != (n,):
        raise HostError(
            f"behaviour {behavior!r}: env.step's {what}: expected shape ({n},), got {array.shape}"
        )
    return array
