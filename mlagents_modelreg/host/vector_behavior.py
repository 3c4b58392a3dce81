"""A gymnasium VectorEnv (NEXT_STEP autoreset) as a one-behaviour MultiBehaviorEnv.

Every slot is reported at every step, in slot order, so ML-Agents' actions for its deciding
(not done) agents come back in that order. A slot whose episode ended is reported done; on the
next step the NEXT_STEP vector env ignores its (placeholder) action and returns its reset
observation, which is reported under a new agent id, as Unity starts a new episode id.

The checks a VectorEnv must pass to be served (a NEXT_STEP VectorEnv, its single spaces as one
behaviour) are here too.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

from mlagents_modelreg.host.behaviors import (
    AgentIds,
    BehaviorSpaces,
    BehaviorStep,
    MultiBehaviorEnv,
    per_agent,
)
from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.spaces import ActionAdapter, BehaviorAdapter


def check_vector_env(behavior: str, env: object) -> VectorEnv:
    """Checks that a factory returned a NEXT_STEP gymnasium VectorEnv.

    Args:
        behavior: Behaviour name, for error messages.
        env: The env the factory returned.

    Returns:
        The env.

    Raises:
        HostError: It is not a VectorEnv, or its autoreset mode is not NEXT_STEP.
    """
    if not isinstance(env, VectorEnv):
        raise HostError(
            f"behaviour {behavior!r}: factory: expected a gymnasium.vector.VectorEnv or a "
            f"MultiBehaviorEnv, got a {type(env).__name__}"
        )
    mode = (env.metadata or {}).get("autoreset_mode", AutoresetMode.NEXT_STEP)
    if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.NEXT_STEP.value):
        raise HostError(
            f"behaviour {behavior!r}: autoreset_mode: expected AutoresetMode.NEXT_STEP (the only "
            f"one supported), got {mode}"
        )
    return env


def vector_env_spaces(behavior: str, env: VectorEnv) -> BehaviorSpaces:
    """The spaces of a VectorEnv's single slot, as one behaviour.

    Args:
        behavior: Behaviour name.
        env: The vector env; it may declare sensor names as ``observation_names``.

    Returns:
        The behaviour's spaces.
    """
    names = getattr(env, "observation_names", None)
    return BehaviorSpaces(
        behavior,
        env.single_observation_space,
        env.single_action_space,
        () if names is None else tuple(str(n) for n in names),
    )


def _expect_result(behavior: str, method: str, result: object, size: int, fields: str) -> tuple:
    if not isinstance(result, tuple) or len(result) != size:
        raise HostError(f"behaviour {behavior!r}: env.{method} must return {fields}")
    return result


class VectorEnvBehavior(MultiBehaviorEnv):
    """Serves one NEXT_STEP VectorEnv as one behaviour, one agent per slot."""

    def __init__(self, behavior: str, env: object, ids: AgentIds | None = None) -> None:
        """Checks the env and derives its behaviour.

        Args:
            behavior: Behaviour name.
            env: The vector env.
            ids: Agent id source (default: a new one).

        Raises:
            HostError: The env is not a NEXT_STEP VectorEnv or a space is unsupported.
        """
        self.env = check_vector_env(behavior, env)
        self.behaviors = (vector_env_spaces(behavior, self.env),)
        self._name = behavior
        self._n = int(self.env.num_envs)
        self._actions: ActionAdapter = BehaviorAdapter.from_spaces(self.behaviors[0]).actions
        self._ids_source = ids or AgentIds()
        self._ids = np.zeros(0, dtype=np.int64)
        self._done = np.zeros(self._n, dtype=bool)
        self._no_flags = np.zeros(self._n, dtype=bool)

    def reset(self, *, seed: int | None = None) -> dict[str, BehaviorStep]:
        """Resets every slot; each gets a new agent id."""
        obs, _info = _expect_result(
            self._name, "reset", self.env.reset(seed=seed), 2, "(obs, info)"
        )
        self._ids = self._ids_source.take(self._n)
        self._done = self._no_flags
        rewards = np.zeros(self._n, dtype=np.float32)
        return {self._name: BehaviorStep(obs, rewards, self._no_flags, self._no_flags, self._ids)}

    def step(self, actions: Mapping[str, np.ndarray]) -> dict[str, BehaviorStep]:
        """Steps every slot; slots done at the last step restart under new ids."""
        restarting = self._done
        decided = actions.get(self._name)
        if restarting.any() or decided is None:
            action = self._actions.placeholder(self._n)
            if decided is not None:
                action[~restarting] = decided
        else:
            action = decided
        obs, reward, terminated, truncated, _info = _expect_result(
            self._name,
            "step",
            self.env.step(action),
            5,
            "(obs, reward, terminated, truncated, info)",
        )
        terminated = per_agent(self._name, "terminated", terminated, bool, self._n)
        truncated = per_agent(self._name, "truncated", truncated, bool, self._n)
        if restarting.any():
            restarted = np.flatnonzero(restarting)
            self._ids = self._ids.copy()
            self._ids[restarted] = self._ids_source.take(len(restarted))
        self._done = terminated | truncated
        return {self._name: BehaviorStep(obs, reward, terminated, truncated, self._ids)}

    def set_environment_parameters(self, parameters: Mapping[str, float]) -> bool:
        """Forwards to the vector env's ``set_environment_parameters``, if it has one."""
        setter = getattr(self.env, "set_environment_parameters", None)
        if setter is None:
            return False
        setter(parameters)
        return True

    def close(self) -> None:
        """Closes the vector env."""
        self.env.close()


def as_multi_behavior(behavior: str, env: object) -> MultiBehaviorEnv:
    """The env a factory returned, as a MultiBehaviorEnv.

    Args:
        behavior: The launcher's behaviour name (used for a VectorEnv).
        env: A MultiBehaviorEnv, or a NEXT_STEP gymnasium VectorEnv.

    Returns:
        The env itself, or the VectorEnv wrapped as one behaviour.

    Raises:
        HostError: It is neither, or a VectorEnv that does not reset at NEXT_STEP.
    """
    if isinstance(env, MultiBehaviorEnv):
        return env
    return VectorEnvBehavior(behavior, env)
