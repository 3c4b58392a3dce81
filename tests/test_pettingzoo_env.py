"""PettingZoo parallel envs as one behaviour: slots, actions, episode ends, seeds, errors."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from gymnasium import spaces
from pettingzoo.utils.env import ParallelEnv

from mlagents_modelreg.envs.gym_factory import EnvSpec, make_vector_env
from mlagents_modelreg.envs.pettingzoo_env import ParallelVectorEnv
from mlagents_modelreg.host.errors import HostError

SEED = 2
REPO = Path(__file__).resolve().parents[1]


class RelayEnv(ParallelEnv):
    """Three agents; each observes [its index, step, last own action, seeded draw].

    Reward of agent k: its action + 0.1 k. The episode is truncated for all after `length`
    steps; agent "a1" is terminated alone at step `a1_ends` (if given).
    """

    metadata: dict[str, Any] = {"name": "relay_v0"}

    def __init__(self, length: int = 3, a1_ends: int | None = None, odd_space: bool = False):
        self.possible_agents = ["a0", "a1", "a2"]
        self.agents: list[str] = []
        self._length, self._a1_ends = length, a1_ends
        self._odd = odd_space
        self._rng = np.random.default_rng()

    def observation_space(self, agent: str) -> spaces.Box:
        size = 5 if self._odd and agent == "a2" else 4
        return spaces.Box(-100.0, 100.0, (size,), np.float32)

    def action_space(self, agent: str) -> spaces.Discrete:
        return spaces.Discrete(3)

    def _obs(self, actions: dict[str, int]) -> dict[str, np.ndarray]:
        return {
            a: np.array([k, self._t, actions.get(a, -1), self._draw], np.float32)
            for k, a in enumerate(self.possible_agents)
            if a in self.agents
        }

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.agents = list(self.possible_agents)
        self._t = 0
        self._draw = float(self._rng.uniform())
        return self._obs({}), {a: {} for a in self.agents}

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        self._t += 1
        acted = {a: int(v) for a, v in actions.items()}
        obs = self._obs(acted)
        rewards = {a: acted[a] + 0.1 * int(a[1]) for a in self.agents}
        terminations = {a: a == "a1" and self._t == self._a1_ends for a in self.agents}
        truncations = {a: self._t >= self._length for a in self.agents}
        self.agents = [a for a in self.agents if not (terminations[a] or truncations[a])]
        return obs, rewards, terminations, truncations, {a: {} for a in obs}


def test_one_slot_per_agent_copy_by_copy_and_actions_reach_their_agent() -> None:
    env = ParallelVectorEnv([RelayEnv, RelayEnv])
    assert env.num_envs == 6
    assert env.single_observation_space.shape == (4,)
    assert env.single_action_space == spaces.Discrete(3)
    obs, _ = env.reset(seed=SEED)
    np.testing.assert_array_equal(obs[:, 0], [0, 1, 2, 0, 1, 2])
    actions = np.array([0, 1, 2, 2, 1, 0])
    obs, reward, terminated, truncated, _ = env.step(actions)
    np.testing.assert_array_equal(obs[:, 2], actions)
    np.testing.assert_allclose(reward, actions + 0.1 * np.array([0, 1, 2, 0, 1, 2]))
    assert not terminated.any() and not truncated.any()


def test_a_shared_time_limit_truncates_all_then_the_copy_resets() -> None:
    env = ParallelVectorEnv([lambda: RelayEnv(length=2)])
    env.reset(seed=SEED)
    env.step(np.zeros(3, np.int64))
    obs, reward, terminated, truncated, _ = env.step(np.ones(3, np.int64))
    assert truncated.all() and not terminated.any()
    obs, reward, terminated, truncated, _ = env.step(np.ones(3, np.int64))
    np.testing.assert_array_equal(obs[:, 1], 0)  # the reset observation (NEXT_STEP)
    np.testing.assert_array_equal(reward, 0)
    assert not (terminated | truncated).any()


def test_an_agent_ending_alone_interrupts_the_others() -> None:
    env = ParallelVectorEnv([lambda: RelayEnv(length=10, a1_ends=2)])
    env.reset(seed=SEED)
    env.step(np.zeros(3, np.int64))
    _, _, terminated, truncated, _ = env.step(np.zeros(3, np.int64))
    np.testing.assert_array_equal(terminated, [False, True, False])
    np.testing.assert_array_equal(truncated, [True, False, True])


def test_copies_get_seed_plus_copy_index() -> None:
    env = ParallelVectorEnv([RelayEnv, RelayEnv])
    draws = env.reset(seed=SEED)[0][:, 3]
    expected = [np.random.default_rng(SEED + c).uniform() for c in (0, 1)]
    np.testing.assert_allclose(draws, np.repeat(expected, 3), rtol=1e-6)


def test_agents_with_different_spaces_are_refused() -> None:
    with pytest.raises(ValueError, match="share one observation .* 'a2' has Box"):
        ParallelVectorEnv([lambda: RelayEnv(odd_space=True)])


def parallel_env(**kwargs: Any) -> RelayEnv:
    """This module as a pettingzoo env spec: ``id: test_pettingzoo_env``."""
    return RelayEnv(**kwargs)


def test_spec_of_kind_pettingzoo_builds_copies_with_kwargs() -> None:
    spec = EnvSpec("test_pettingzoo_env", kind="pettingzoo", kwargs={"length": 1})
    env = make_vector_env(spec, copies=2, behavior="Relay")
    env.reset(seed=SEED)
    _, _, _, truncated, _ = env.step(np.zeros(6, np.int64))
    assert env.num_envs == 6 and truncated.all()


def test_missing_pettingzoo_module_is_reported() -> None:
    spec = EnvSpec("pettingzoo.nowhere.ghost_v0", kind="pettingzoo")
    with pytest.raises(HostError, match="behaviour 'Ghost' .*needs the Python package"):
        make_vector_env(spec, copies=1, behavior="Ghost")


def test_pursuit_launcher_serves_eight_pursuers() -> None:
    pytest.importorskip("pygame", reason="pettingzoo.sisl imports pygame")
    from mlagents_modelreg.envs.gym_factory import load_spec

    env = make_vector_env(load_spec(REPO / "envs" / "Pursuit.env.yaml"), copies=1, behavior="P")
    obs, _ = env.reset(seed=SEED)
    assert obs.shape == (8, 7, 7, 3) and env.single_action_space == spaces.Discrete(5)
    env.close()
