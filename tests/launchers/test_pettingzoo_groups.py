"""Behaviours and teams of PettingZoo agents: default grouping and the spec keys' errors."""

from __future__ import annotations

import pytest
from gymnasium import spaces

from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.launchers.factory import make_vector_env
from mlagents_modelreg.launchers.pettingzoo_groups import agent_prefix, group_behaviours
from mlagents_modelreg.launchers.spec import EnvSpec, EnvSpecError

BOX2, BOX3 = spaces.Box(-1, 1, (2,)), spaces.Box(-1, 1, (3,))
ACT = spaces.Discrete(4)


def _spec(**keys) -> dict:
    return {"kind": "pettingzoo", "id": "fixtures.parallel_envs", **keys}


@pytest.mark.parametrize(
    ("agent", "prefix"),
    [("adversary_0", "adversary"), ("agent_12", "agent"), ("red_team_3", "red_team"), ("x", "x")],
)
def test_agent_prefix_drops_a_trailing_number(agent: str, prefix: str) -> None:
    assert agent_prefix(agent) == prefix


def test_same_spaces_and_prefix_share_a_behaviour() -> None:
    agent_spaces = {"adversary_0": (BOX3, ACT), "agent_0": (BOX2, ACT), "agent_1": (BOX2, ACT)}
    groups = group_behaviours("Game", list(agent_spaces), agent_spaces.__getitem__)
    assert groups == {"Game_adversary": ("adversary_0",), "Game_agent": ("agent_0", "agent_1")}


def test_one_group_is_named_after_the_launcher() -> None:
    agent_spaces = {"pursuer_0": (BOX2, ACT), "pursuer_1": (BOX2, ACT)}
    assert group_behaviours("Pursuit", list(agent_spaces), agent_spaces.__getitem__) == {
        "Pursuit": ("pursuer_0", "pursuer_1")
    }


def test_a_prefix_with_two_kinds_of_spaces_names_groups_by_first_agent() -> None:
    agent_spaces = {"agent_0": (BOX2, ACT), "agent_1": (BOX3, ACT), "agent_2": (BOX2, ACT)}
    groups = group_behaviours("Game", list(agent_spaces), agent_spaces.__getitem__)
    assert groups == {"Game_agent_0": ("agent_0", "agent_2"), "Game_agent_1": ("agent_1",)}


@pytest.mark.parametrize(
    ("keys", "message"),
    [
        ({"behaviors": ["hunter_0"]}, r"behaviors: expected a mapping of names to lists"),
        (
            {"behaviors": {"Pack": "hunter_0"}},
            r"behaviors\.Pack: expected a non-empty list of agent names, got 'hunter_0'",
        ),
        ({"behaviors": {"Pack": []}}, r"behaviors\.Pack: expected a non-empty list"),
        (
            {"behaviors": {"A": ["hunter_0"], "B": ["hunter_0"]}},
            r"behaviors\.B: expected each agent in one entry only, got 'hunter_0', which is "
            r"already in behaviors\.A",
        ),
        ({"behaviors": {"A b?": ["hunter_0"]}}, r"behaviors: expected names of letters.*'A b\?'"),
        ({"teams": {"red": [3]}}, r"teams\.red: expected a non-empty list of agent names"),
        (
            {"kind": "gymnasium", "id": "CartPole-v1", "behaviors": {"A": ["x"]}},
            r"behaviors: expected only with kind pettingzoo, got kind 'gymnasium'$",
        ),
    ],
)
def test_malformed_mappings_are_refused_when_the_spec_is_read(keys: dict, message: str) -> None:
    with pytest.raises(EnvSpecError, match=r"^test\.env\.yaml: " + message):
        EnvSpec.from_dict(_spec(**keys), source="test.env.yaml")


@pytest.mark.parametrize(
    ("keys", "message"),
    [
        (
            {"behaviors": {"Pack": ["hunter_0", "hunter_9"], "Prey": ["prey_0"]}},
            "behaviors.Pack: expected agents of possible_agents ['hunter_0', 'hunter_1', "
            "'prey_0'], got 'hunter_9'",
        ),
        (
            {"behaviors": {"Pack": ["hunter_0"], "Prey": ["prey_0"]}},
            "behaviors: expected every agent of possible_agents in a behaviour, got none for "
            "'hunter_1'",
        ),
        (
            {"behaviors": {"All": ["hunter_0", "hunter_1", "prey_0"]}},
            "behaviors.All: expected the spaces of 'hunter_0' (observation Box(-100.0, 100.0, "
            "(5,), float32), action Box(-1.0, 1.0, (2,), float32)) for every agent, got "
            "observation Box(-100.0, 100.0, (3,), float32), action Discrete(3) for 'prey_0'",
        ),
        (
            {"teams": {"red": ["hunter_0", "wolf_0"]}},
            "teams.red: expected agents of possible_agents ['hunter_0', 'hunter_1', 'prey_0'], "
            "got 'wolf_0'",
        ),
    ],
)
def test_mappings_that_do_not_fit_the_agents_are_refused_at_launch(
    keys: dict, message: str
) -> None:
    spec = EnvSpec.from_dict(_spec(**keys))
    with pytest.raises(HostError) as raised:
        make_vector_env(spec, copies=1, behavior="Hunt")
    assert str(raised.value) == (f"behaviour 'Hunt' (pettingzoo fixtures.parallel_envs): {message}")


def test_mappings_survive_a_round_trip_through_the_spec_file() -> None:
    keys = {"behaviors": {"Pack": ["hunter_0", "hunter_1"], "Prey": ["prey_0"]}, "teams": {}}
    spec = EnvSpec.from_dict(_spec(**keys))
    assert spec.behaviours == {"Pack": ("hunter_0", "hunter_1"), "Prey": ("prey_0",)}
    assert spec.teams == {}
    assert EnvSpec.from_dict(spec.to_dict()) == spec
    assert list(spec.to_dict())[-2:] == ["behaviors", "teams"]
    assert "behaviors" not in EnvSpec.from_dict(_spec()).to_dict()
