"""PettingZoo parallel envs as behaviours: grouping, actions, dead agents, resets, ids, seeds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fixtures.parallel_envs import HuntEnv
from gymnasium import spaces

from mlagents_modelreg.envs.pettingzoo_env import PettingZooBehaviors
from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.launchers.factory import make_vector_env
from mlagents_modelreg.launchers.spec import EnvSpec, load_spec

SEED = 2
REPO = Path(__file__).resolve().parents[2]
HUNTER, PREY = "Hunt_hunter", "Hunt_prey"


def _env(copies: int = 1, **kwargs) -> PettingZooBehaviors:
    return PettingZooBehaviors("Hunt", [lambda: HuntEnv(**kwargs)] * copies)


def _actions(reports: dict, hunter: np.ndarray | None = None) -> dict[str, np.ndarray]:
    running = {name: ~(r.terminated | r.truncated) for name, r in reports.items()}
    n_hunters, n_prey = int(running[HUNTER].sum()), int(running[PREY].sum())
    if hunter is None:
        hunter = np.zeros((n_hunters, 2), np.float32)
    return {HUNTER: hunter, PREY: np.full(n_prey, 2, np.int64)}


def test_agents_of_different_prefixes_are_two_behaviours_named_after_the_launcher() -> None:
    env = _env()
    assert [b.name for b in env.behaviors] == [HUNTER, PREY]
    hunter, prey = env.behaviors
    assert hunter.observation_space.shape == (5,) and prey.observation_space.shape == (3,)
    assert hunter.action_space.shape == (2,) and prey.action_space == spaces.Discrete(3)


def test_one_group_keeps_the_launcher_name() -> None:
    spec = EnvSpec(
        "fixtures.parallel_envs",
        kind="pettingzoo",
        behaviours={"Pack": ("hunter_0", "hunter_1"), "Prey": ("prey_0",)},
    )
    env = make_vector_env(spec, copies=1, behavior="Hunt")
    assert [b.name for b in env.behaviors] == ["Pack", "Prey"]


def test_agents_are_reported_copy_by_copy_with_unique_ids_and_team_group_ids() -> None:
    env = _env(copies=2)
    reports = env.reset(seed=SEED)
    hunters, prey = reports[HUNTER], reports[PREY]
    np.testing.assert_array_equal(hunters.observations[:, 0], [0, 1, 0, 1])
    np.testing.assert_array_equal(prey.observations[:, 0], [2, 2])
    ids = [*hunters.agent_ids, *prey.agent_ids]
    assert len(set(ids)) == 6
    # One team per behaviour and copy: copy 0 hunters 1, prey 2; copy 1 hunters 3, prey 4.
    np.testing.assert_array_equal(hunters.group_ids, [1, 1, 3, 3])
    np.testing.assert_array_equal(prey.group_ids, [2, 4])


def test_explicit_teams_and_no_teams() -> None:
    def groups(teams) -> list[int]:
        env = PettingZooBehaviors("Hunt", [HuntEnv] * 2, teams=teams)
        reports = env.reset(seed=SEED)
        return [*reports[HUNTER].group_ids, *reports[PREY].group_ids]

    assert groups({"all": ("hunter_0", "hunter_1", "prey_0")}) == [1, 1, 2, 2, 1, 2]
    assert groups({"one": ("hunter_1",)}) == [0, 1, 0, 2, 0, 0]
    assert groups({}) == [0] * 6


def test_each_action_reaches_its_agent() -> None:
    env = _env(copies=2)
    env.reset(seed=SEED)
    hunter_actions = np.array([[0.1, 0.2], [0.3, 0.4], [0.5, 0.6], [0.7, 0.8]], np.float32)
    reports = env.step({HUNTER: hunter_actions, PREY: np.array([1, 2])})
    np.testing.assert_allclose(reports[HUNTER].observations[:, 2:4], hunter_actions)
    np.testing.assert_allclose(reports[HUNTER].rewards, hunter_actions[:, 0])
    np.testing.assert_array_equal(reports[PREY].observations[:, 2], [1, 2])
    np.testing.assert_allclose(reports[PREY].rewards, [0.1, 0.2])


def test_a_dead_agent_is_reported_done_once_while_the_others_go_on() -> None:
    env = _env(length=5, hunter_dies=2)
    first = env.reset(seed=SEED)
    reports = env.step(_actions(first))
    reports = env.step(_actions(reports))  # hunter_1 dies
    hunters = reports[HUNTER]
    np.testing.assert_array_equal(hunters.terminated, [False, True])
    assert not hunters.truncated.any()
    dead_id = hunters.agent_ids[1]
    # Next step: only hunter_0 acts, and hunter_1 is no longer reported.
    reports = env.step(_actions(reports, hunter=np.array([[0.5, -0.5]], np.float32)))
    hunters = reports[HUNTER]
    assert list(hunters.agent_ids) == [first[HUNTER].agent_ids[0]]
    assert dead_id not in hunters.agent_ids
    np.testing.assert_allclose(hunters.observations[0, 2:4], [0.5, -0.5])


def test_a_copy_resets_when_all_its_agents_are_done_with_new_ids() -> None:
    env = _env(length=2)
    first = env.reset(seed=SEED)
    old_ids = {*first[HUNTER].agent_ids, *first[PREY].agent_ids}
    reports = env.step(_actions(first))
    reports = env.step(_actions(reports))  # the time limit
    hunters, prey = reports[HUNTER], reports[PREY]
    # The truncated agents, then the new episode's agents, in the same report.
    np.testing.assert_array_equal(hunters.truncated, [True, True, False, False])
    assert not hunters.terminated.any()
    assert set(hunters.agent_ids[:2]) <= old_ids and not set(hunters.agent_ids[2:]) & old_ids
    np.testing.assert_array_equal(hunters.observations[2:, 1], 0)  # step 0 of the new episode
    np.testing.assert_array_equal(hunters.rewards[2:], 0)
    assert list(prey.truncated) == [True, False] and prey.agent_ids[1] not in old_ids
    assert env.envs[0].resets == 2


def test_copies_get_seed_plus_copy_index() -> None:
    env = _env(copies=2)
    draws = env.reset(seed=SEED)[HUNTER].observations[:, 4]
    expected = [np.random.default_rng(SEED + c).uniform() for c in (0, 1)]
    np.testing.assert_allclose(draws, np.repeat(expected, 2), rtol=1e-6)


def test_missing_actions_for_running_agents_are_an_error() -> None:
    env = _env()
    env.reset(seed=SEED)
    with pytest.raises(HostError, match="behaviour 'Hunt_prey': expected 1 actions, got none"):
        env.step({HUNTER: np.zeros((2, 2), np.float32)})


def test_spec_of_kind_pettingzoo_builds_copies_with_kwargs() -> None:
    spec = EnvSpec("fixtures.parallel_envs", kind="pettingzoo", kwargs={"length": 1})
    env = make_vector_env(spec, copies=2, behavior="Hunt")
    reports = env.step(_actions(env.reset(seed=SEED)))
    assert len(reports[HUNTER].agent_ids) == 8  # 4 truncated, 4 new
    assert reports[HUNTER].truncated.sum() == 4


def test_missing_pettingzoo_module_is_reported() -> None:
    spec = EnvSpec("pettingzoo.nowhere.ghost_v0", kind="pettingzoo")
    with pytest.raises(HostError, match=r"behaviour 'Ghost' .*needs the Python package"):
        make_vector_env(spec, copies=1, behavior="Ghost")


def test_pursuit_launcher_serves_eight_pursuers_as_one_behaviour() -> None:
    pytest.importorskip("pygame", reason="pettingzoo.sisl imports pygame")
    env = make_vector_env(load_spec(REPO / "envs" / "Pursuit.env.yaml"), copies=1, behavior="P")
    (behaviour,) = env.behaviors
    assert behaviour.name == "P" and behaviour.action_space == spaces.Discrete(5)
    assert env.reset(seed=SEED)["P"].observations.shape == (8, 7, 7, 3)
    env.close()


def test_knights_archers_zombies_launcher_serves_two_behaviours() -> None:
    pytest.importorskip("pygame", reason="pettingzoo.butterfly imports pygame")
    spec = load_spec(REPO / "envs" / "KnightsArchersZombies.env.yaml")
    env = make_vector_env(spec, copies=1, behavior="KAZ")
    assert [b.name for b in env.behaviors] == ["KAZ_archer", "KAZ_knight"]
    reports = env.reset(seed=SEED)
    assert reports["KAZ_archer"].observations.shape == (2, 135)  # 27 x 5, flattened
    assert reports["KAZ_knight"].observations.shape == (2, 135)
    env.close()


def test_reset_starts_every_agent_again_under_new_ids() -> None:
    env = _env(length=10)
    first = env.reset(seed=SEED)
    env.step(_actions(first))
    again = env.reset()
    old = {*first[HUNTER].agent_ids, *first[PREY].agent_ids}
    assert not {*again[HUNTER].agent_ids, *again[PREY].agent_ids} & old
    np.testing.assert_array_equal(again[HUNTER].observations[:, 1], 0)
    assert not (again[HUNTER].terminated | again[HUNTER].truncated).any()
