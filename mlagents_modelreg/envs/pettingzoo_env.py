"""PettingZoo parallel environments as a MultiBehaviorEnv: agents of one or several behaviours.

Each agent of each copy is one ML-Agents agent. Agents are grouped into behaviours and teams as
:mod:`mlagents_modelreg.launchers.pettingzoo_groups` describes; each team of each copy has its own
group id. Within a behaviour, agents are reported copy by copy, in ``possible_agents`` order.

Episodes follow PettingZoo: an agent that is terminated or truncated, or that leaves
``env.agents`` without either, is reported done once (terminated unless truncated) and then no
more until its copy resets, while the other agents of its copy go on. An agent that joins
``env.agents`` later starts an episode. When a copy has no running agents left, it is reset at
once and its agents start new episodes, under new agent ids, in the same report (as Unity
starts a new episode id). The first reset seeds copy ``c`` with ``seed + c``.

Rank-2 Box observations (lists of entities, as in knights_archers_zombies) are flattened to
vectors; the host serves rank-1 (vector) and rank-3 (image) Boxes.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo.utils.env import ParallelEnv

from mlagents_modelreg.host.behaviors import (
    AgentIds,
    BehaviorSpaces,
    BehaviorStep,
    MultiBehaviorEnv,
)
from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.launchers.pettingzoo_groups import group_behaviours, team_numbers
from mlagents_modelreg.launchers.spec import AgentMapping


def _served_space(space: spaces.Space) -> spaces.Space:
    """The observation space as served: rank-2 Boxes flattened."""
    if isinstance(space, spaces.Box) and len(space.shape) == 2:
        return spaces.Box(space.low.reshape(-1), space.high.reshape(-1), dtype=space.dtype)
    return space


def _zeros(space: spaces.Space) -> Any:
    if isinstance(space, spaces.Tuple):
        return tuple(_zeros(member) for member in space.spaces)
    assert space.shape is not None and space.dtype is not None, f"a space without shape: {space}"
    return np.zeros(space.shape, dtype=space.dtype)


def _stack(space: spaces.Space, rows: Sequence[Any]) -> Any:
    if isinstance(space, spaces.Tuple):
        return tuple(
            _stack(member, [row[i] for row in rows]) for i, member in enumerate(space.spaces)
        )
    shape = space.shape or ()
    if not rows:
        return np.zeros((0, *shape), dtype=space.dtype)
    return np.stack([np.asarray(row).reshape(shape) for row in rows])


class _Report:
    """What one behaviour reports at one step, gathered agent by agent."""

    def __init__(self) -> None:
        self.observations: list[Any] = []
        self.rewards: list[float] = []
        self.terminated: list[bool] = []
        self.truncated: list[bool] = []
        self.agent_ids: list[int] = []
        self.group_ids: list[int] = []
        self.deciding: list[tuple[int, str]] = []

    def add(
        self,
        where: tuple[int, str],
        ids: tuple[int, int],
        obs: Any,
        reward: float,
        flags: tuple[bool, bool] = (False, False),
    ) -> None:
        """Adds one agent.

        Args:
            where: (copy, agent name).
            ids: (agent id, group id).
            obs: Its observation.
            reward: Its reward.
            flags: (terminated, truncated).
        """
        self.observations.append(obs)
        self.rewards.append(reward)
        self.terminated.append(flags[0])
        self.truncated.append(flags[1])
        self.agent_ids.append(ids[0])
        self.group_ids.append(ids[1])
        if not (flags[0] or flags[1]):
            self.deciding.append(where)

    def step(self, space: spaces.Space) -> BehaviorStep:
        return BehaviorStep(
            _stack(space, self.observations),
            np.asarray(self.rewards, dtype=np.float32),
            np.asarray(self.terminated, dtype=bool),
            np.asarray(self.truncated, dtype=bool),
            np.asarray(self.agent_ids, dtype=np.int64),
            np.asarray(self.group_ids, dtype=np.int64),
        )


class PettingZooBehaviors(MultiBehaviorEnv):
    """Copies of a PettingZoo ParallelEnv, their agents grouped into behaviours and teams."""

    def __init__(
        self,
        launcher: str,
        env_fns: Sequence[Callable[[], ParallelEnv]],
        *,
        behaviours: AgentMapping | None = None,
        teams: AgentMapping | None = None,
    ) -> None:
        """Makes the copies and groups their agents.

        Args:
            launcher: The launcher's name: the behaviour name when all agents form one group,
                the prefix of the default behaviour names otherwise.
            env_fns: One callable per copy, each returning a fresh ParallelEnv.
            behaviours: Behaviour name -> agents (a spec's ``behaviors:``); None for the
                default grouping.
            teams: Team name -> agents (a spec's ``teams:``); None for one team per behaviour.

        Raises:
            ValueError: No copies or no agents.
            EnvSpecError: ``behaviours`` or ``teams`` do not fit the env's agents.
        """
        if not env_fns:
            raise ValueError("PettingZooBehaviors: env_fns: expected at least one copy, got 0")
        self.envs = [make() for make in env_fns]
        first = self.envs[0]
        self.agent_names = list(first.possible_agents)
        if not self.agent_names:
            raise ValueError(
                f"PettingZoo env {first!r}: possible_agents: expected at least one agent, got none"
            )
        self._spaces = {
            agent: (_served_space(first.observation_space(agent)), first.action_space(agent))
            for agent in self.agent_names
        }
        groups = group_behaviours(launcher, self.agent_names, self._spaces.__getitem__, behaviours)
        self.behaviors = tuple(
            BehaviorSpaces(name, *self._spaces[members[0]]) for name, members in groups.items()
        )
        self.behaviour_of = {
            agent: index for index, members in enumerate(groups.values()) for agent in members
        }
        self._teams, self._team_count = team_numbers(self.agent_names, groups, teams)
        self._ids = AgentIds()
        self._live: list[dict[str, int]] = [{} for _ in self.envs]  # agent -> id, running
        self._finished: list[set[str]] = [set() for _ in self.envs]  # ended this episode
        self._deciding: list[list[tuple[int, str]]] = [[] for _ in self.behaviors]

    def group_id(self, copy: int, agent: str) -> int:
        """The group id of an agent of a copy: 0 for no team."""
        team = self._teams[agent]
        return copy * self._team_count + team if team else 0

    def _start(self, copy: int, agent: str, obs: Any, reports: list[_Report]) -> None:
        """Starts an agent's episode under a new id and reports its first observation."""
        agent_id = int(self._ids.take(1)[0])
        self._live[copy][agent] = agent_id
        observation = obs.get(agent)
        if observation is None:
            observation = _zeros(self._spaces[agent][0])
        ids = (agent_id, self.group_id(copy, agent))
        reports[self.behaviour_of[agent]].add((copy, agent), ids, observation, 0.0)

    def _reset_copy(self, copy: int, seed: int | None, reports: list[_Report]) -> None:
        env = self.envs[copy]
        obs, _ = env.reset(seed=seed)
        self._live[copy] = {}
        self._finished[copy] = set()
        for agent in self.agent_names:
            if agent in env.agents:
                self._start(copy, agent, obs, reports)

    def _finish(self, reports: list[_Report]) -> dict[str, BehaviorStep]:
        self._deciding = [report.deciding for report in reports]
        return {
            b.name: report.step(b.observation_space)
            for b, report in zip(self.behaviors, reports, strict=True)
        }

    def reset(self, *, seed: int | None = None) -> dict[str, BehaviorStep]:
        """Resets every copy; every agent starts an episode under a new id.

        Args:
            seed: Copy c is reset with ``seed + c`` (None: unseeded).

        Returns:
            Per behaviour, its agents' first observations.
        """
        reports = [_Report() for _ in self.behaviors]
        for copy in range(len(self.envs)):
            self._reset_copy(copy, None if seed is None else seed + copy, reports)
        return self._finish(reports)

    def _copy_actions(self, actions: Mapping[str, np.ndarray]) -> list[dict[str, Any]]:
        per_copy: list[dict[str, Any]] = [{} for _ in self.envs]
        for behaviour, deciding in zip(self.behaviors, self._deciding, strict=True):
            if not deciding:
                continue
            batch = actions.get(behaviour.name)
            if batch is None or len(batch) != len(deciding):
                got = "none" if batch is None else len(batch)
                raise HostError(
                    f"behaviour {behaviour.name!r}: expected {len(deciding)} actions, got {got}"
                )
            for (copy, agent), action in zip(deciding, batch, strict=True):
                per_copy[copy][agent] = action
        return per_copy

    def step(self, actions: Mapping[str, np.ndarray]) -> dict[str, BehaviorStep]:
        """Steps every copy with its running agents' actions.

        Args:
            actions: Per behaviour, one action per agent of its last report that is running.

        Returns:
            Per behaviour: its running agents, those that ended at this step (once), and the
            first observation of agents whose episode starts.
        """
        reports = [_Report() for _ in self.behaviors]
        for copy, (env, step_actions) in enumerate(
            zip(self.envs, self._copy_actions(actions), strict=True)
        ):
            obs, rewards, terminations, truncations, _ = env.step(step_actions)
            live = self._live[copy]
            still_there = set(env.agents)
            for agent in self.agent_names:
                if agent not in live:
                    continue
                truncated = bool(truncations.get(agent, False))
                terminated = bool(terminations.get(agent, False)) or (
                    agent not in still_there and not truncated
                )
                observation = obs.get(agent)
                if observation is None:
                    observation = _zeros(self._spaces[agent][0])
                ids = (live[agent], self.group_id(copy, agent))
                reward = float(rewards.get(agent, 0.0))
                reports[self.behaviour_of[agent]].add(
                    (copy, agent), ids, observation, reward, (terminated, truncated)
                )
                if terminated or truncated:
                    del live[agent]
                    self._finished[copy].add(agent)
            for agent in self.agent_names:
                if agent in still_there and agent not in live and agent not in self._finished[copy]:
                    self._start(copy, agent, obs, reports)  # joined the episode
            if not live:
                self._reset_copy(copy, None, reports)
        return self._finish(reports)

    def close(self) -> None:
        """Closes every copy."""
        for env in self.envs:
            env.close()
