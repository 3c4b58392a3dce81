"""PettingZoo parallel environments as one gymnasium vector env: one slot per agent.

ML-Agents sees every agent of every copy as an agent of one behaviour, which is right when all
agents share one observation and one action space (checked). Slots are ordered copy by copy,
agents in ``possible_agents`` order, so slot ``c * n_agents + k`` is agent k of copy c.

Episodes: a copy's episode ends when one of its agents is terminated or truncated. Agents
that finish at the same step (the usual case: a shared time limit, a team goal) keep their
own flags; if some agents of the copy are still running, they are reported as truncated
(an interruption, which the trainer bootstraps), because the environment host has no way to
keep a finished agent's slot idle while the others go on. The copy resets at the next step
(NEXT_STEP autoreset), with seed ``seed + copy index`` at the first reset.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from pettingzoo.utils.env import ParallelEnv


class ParallelVectorEnv(VectorEnv):
    """Copies of a PettingZoo ParallelEnv whose agents share their spaces, as one VectorEnv."""

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, env_fns: Sequence[Callable[[], ParallelEnv]]) -> None:
        """Makes the copies and checks that their agents share spaces.

        Args:
            env_fns: One callable per copy, each returning a fresh ParallelEnv.

        Raises:
            ValueError: No copies, no agents, or agents with different spaces.
        """
        if not env_fns:
            raise ValueError("ParallelVectorEnv needs at least one copy, actual value: 0")
        self.envs = [make() for make in env_fns]
        first = self.envs[0]
        self.agent_ids = list(first.possible_agents)
        if not self.agent_ids:
            raise ValueError(f"the PettingZoo env {first!r} has no possible_agents")
        observation_space = first.observation_space(self.agent_ids[0])
        action_space = first.action_space(self.agent_ids[0])
        for agent in self.agent_ids[1:]:
            if (
                first.observation_space(agent) != observation_space
                or first.action_space(agent) != action_space
            ):
                raise ValueError(
                    "all agents must share one observation and one action space to be one "
                    f"behaviour; {self.agent_ids[0]!r} has {observation_space} and "
                    f"{action_space}, {agent!r} has {first.observation_space(agent)} and "
                    f"{first.action_space(agent)}"
                )
        self.num_agents = len(self.agent_ids)
        self.num_envs = len(self.envs) * self.num_agents
        self.single_observation_space = observation_space
        self.single_action_space = action_space
        self.observation_space = batch_space(observation_space, self.num_envs)
        self.action_space = batch_space(action_space, self.num_envs)
        self.render_mode = getattr(first, "render_mode", None)
        self._observations = np.zeros(
            (self.num_envs, *observation_space.shape), dtype=observation_space.dtype
        )
        self._autoreset = np.zeros(len(self.envs), dtype=bool)

    def _slots(self, copy: int) -> slice:
        return slice(copy * self.num_agents, (copy + 1) * self.num_agents)

    def _store(self, copy: int, observations: dict[Any, Any]) -> None:
        rows = self._observations[self._slots(copy)]
        for k, agent in enumerate(self.agent_ids):
            if agent in observations:
                rows[k] = observations[agent]
            else:
                rows[k] = 0

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Resets every copy; an int seed gives copy c the seed ``seed + c``.

        Args:
            seed: None, an int, or one seed per copy.
            options: Passed to every copy's reset.

        Returns:
            Observations of every slot and an empty info dict.
        """
        if seed is None or isinstance(seed, int):
            seeds: list[int | None] = [
                None if seed is None else seed + c for c in range(len(self.envs))
            ]
        else:
            seeds = list(seed)
        for copy, env in enumerate(self.envs):
            observations, _ = env.reset(seed=seeds[copy], options=options)
            self._store(copy, observations)
        self._autoreset[:] = False
        return self._observations.copy(), {}

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Steps every copy with its agents' actions; copies that ended last step reset.

        Args:
            actions: One action per slot.

        Returns:
            Observations, rewards, terminated and truncated flags of every slot, and an empty
            info dict.
        """
        actions = np.asarray(actions)
        rewards = np.zeros(self.num_envs, dtype=np.float64)
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        for copy, env in enumerate(self.envs):
            slots = self._slots(copy)
            if self._autoreset[copy]:
                observations, _ = env.reset()
                self._store(copy, observations)
                self._autoreset[copy] = False
                continue
            live = set(env.agents)
            copy_actions = actions[slots]
            step_actions = {
                agent: copy_actions[k] for k, agent in enumerate(self.agent_ids) if agent in live
            }
            observations, reward, term, trunc, _ = env.step(step_actions)
            self._store(copy, observations)
            for slot, agent in zip(range(slots.start, slots.stop), self.agent_ids, strict=True):
                rewards[slot] = float(reward.get(agent, 0.0))
                terminated[slot] = bool(term.get(agent, False))
                truncated[slot] = bool(trunc.get(agent, False))
            done = terminated[slots] | truncated[slots]
            if done.any() or not env.agents:
                truncated[slots] |= ~done  # the others are interrupted with the copy
                self._autoreset[copy] = True
        return self._observations.copy(), rewards, terminated, truncated, {}

    def close_extras(self, **kwargs: Any) -> None:
        """Closes every copy."""
        for env in self.envs:
            env.close()
