"""A PettingZoo env of two behaviours through the host, as ML-Agents' UnityEnvironment sees it.

The launcher serves tests/fixtures/parallel_envs.py (two hunters with continuous actions, one
prey with discrete actions; observations echo the actions received) from an env spec.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mlagents_modelreg.launchers import make_launcher
from mlagents_modelreg.launchers.spec import EnvSpec
from mlagents_modelreg.launchers.via_host import started_via_host

TESTS = Path(__file__).resolve().parents[1]
HUNTER, PREY = "Hunt_hunter?team=0", "Hunt_prey?team=0"


@pytest.fixture(autouse=True)
def _fixtures_importable(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MLAGENTS_MODELREG_PYTHON", sys.executable)
    monkeypatch.setenv("PYTHONPATH", str(TESTS))


@contextmanager
def _hunt(tmp_path: Path, copies: int = 2, **kwargs: Any) -> Iterator[Any]:
    spec = EnvSpec("fixtures.parallel_envs", kind="pettingzoo", kwargs=kwargs, copies=copies)
    launcher, _ = make_launcher.write_launcher("Hunt", spec, tmp_path)
    with started_via_host(launcher, str(tmp_path), timeout_wait=10) as env:
        env.reset()
        yield env


def _act(env: Any, hunter: np.ndarray | None = None, prey: np.ndarray | None = None) -> None:
    from mlagents_envs.base_env import ActionTuple

    if hunter is not None:
        env.set_actions(HUNTER, ActionTuple(continuous=hunter.astype(np.float32)))
    if prey is not None:
        env.set_actions(PREY, ActionTuple(discrete=prey.astype(np.int32).reshape(-1, 1)))
    env.step()


def test_two_behaviours_with_their_shapes_agents_ids_and_groups(tmp_path: Path) -> None:
    with _hunt(tmp_path) as env:
        specs = env.behavior_specs
        hunters, hunters_done = env.get_steps(HUNTER)
        prey, prey_done = env.get_steps(PREY)
    assert sorted(specs) == [HUNTER, PREY]
    assert [o.shape for o in specs[HUNTER].observation_specs] == [(5,)]
    assert specs[HUNTER].action_spec.continuous_size == 2
    assert [o.shape for o in specs[PREY].observation_specs] == [(3,)]
    assert specs[PREY].action_spec.discrete_branches == (3,)
    assert (len(hunters), len(prey), len(hunters_done), len(prey_done)) == (4, 2, 0, 0)
    np.testing.assert_array_equal(hunters.obs[0][:, 0], [0, 1, 0, 1])  # copy by copy
    assert len({*hunters.agent_id, *prey.agent_id}) == 6
    # Each behaviour of each copy is a team: copy 0 hunters 1, prey 2; copy 1 hunters 3, prey 4.
    np.testing.assert_array_equal(hunters.group_id, [1, 1, 3, 3])
    np.testing.assert_array_equal(prey.group_id, [2, 4])


def test_each_behaviour_s_actions_reach_its_agents(tmp_path: Path) -> None:
    with _hunt(tmp_path, length=50) as env:
        for step in range(3):
            hunters, _ = env.get_steps(HUNTER)
            prey, _ = env.get_steps(PREY)
            sent_hunter = {
                int(i): np.array([i * 0.01, -step * 0.1], np.float32) for i in hunters.agent_id
            }
            sent_prey = {int(i): (int(i) + step) % 3 for i in prey.agent_id}
            _act(
                env,
                np.stack([sent_hunter[int(i)] for i in hunters.agent_id]),
                np.array([sent_prey[int(i)] for i in prey.agent_id]),
            )
            hunters, _ = env.get_steps(HUNTER)
            prey, _ = env.get_steps(PREY)
            for k, agent_id in enumerate(hunters.agent_id):
                np.testing.assert_allclose(hunters.obs[0][k, 2:4], sent_hunter[int(agent_id)])
                assert hunters.reward[k] == pytest.approx(sent_hunter[int(agent_id)][0])
            for k, agent_id in enumerate(prey.agent_id):
                assert prey.obs[0][k, 2] == sent_prey[int(agent_id)]


def test_a_dead_agent_is_terminal_once_and_its_copy_resets_when_all_are_done(
    tmp_path: Path,
) -> None:
    with _hunt(tmp_path, copies=1, length=4, hunter_dies=2) as env:
        first_hunters, _ = env.get_steps(HUNTER)
        first_prey, _ = env.get_steps(PREY)
        _act(env, np.zeros((2, 2)), np.ones(1))
        _act(env, np.zeros((2, 2)), np.ones(1))  # hunter_1 dies
        hunters, terminal = env.get_steps(HUNTER)
        assert list(terminal.agent_id) == [first_hunters.agent_id[1]]
        assert not terminal.interrupted[0]
        assert list(hunters.agent_id) == [first_hunters.agent_id[0]]

        _act(env, np.zeros((1, 2)), np.ones(1))  # the others go on without it
        hunters, terminal = env.get_steps(HUNTER)
        assert len(terminal) == 0 and list(hunters.agent_id) == [first_hunters.agent_id[0]]
        np.testing.assert_array_equal(hunters.obs[0][:, 1], [3])

        _act(env, np.zeros((1, 2)), np.ones(1))  # the time limit ends the episode
        hunters, terminal = env.get_steps(HUNTER)
        prey, prey_terminal = env.get_steps(PREY)
    old = {*first_hunters.agent_id, *first_prey.agent_id}
    assert list(terminal.agent_id) == [first_hunters.agent_id[0]] and terminal.interrupted[0]
    assert list(prey_terminal.agent_id) == [first_prey.agent_id[0]]
    # The new episode starts in the same step, under new ids.
    assert len(hunters) == 2 and len(prey) == 1
    assert not {*hunters.agent_id, *prey.agent_id} & old
    np.testing.assert_array_equal(hunters.obs[0][:, 1], [0, 0])
