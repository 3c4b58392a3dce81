"""Which behaviour and which team each agent of a PettingZoo env belongs to.

Behaviours: by default, agents whose observation and action spaces are equal and whose names
have the same prefix (the text before a trailing ``_<number>``: ``adversary_0`` ->
``adversary``) share one behaviour. With one such group it is named after the launcher; with
several, ``<launcher>_<prefix>`` (``<launcher>_<first agent>`` where two groups share a prefix).
An env spec's ``behaviors:`` mapping (behaviour name -> agents) replaces that grouping; its
names are used as they are.

Teams: by default the agents of one behaviour in one environment copy form a team. An env
spec's ``teams:`` mapping (team name -> agents) replaces that; agents it does not list belong to
no team, and ``teams: {}`` gives no teams at all. Each team of each copy gets its own nonzero
group id (ML-Agents' ``group_id``, which its POCA trainer reads); agents of no team get 0.

The shape of both keys is checked when the spec loads
(:func:`mlagents_modelreg.launchers.spec.parse_agent_mapping`); the checks here need the env's
agents and their spaces.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence

from gymnasium import spaces

from mlagents_modelreg.launchers.spec import AgentMapping, EnvSpecError

_NUMBERED = re.compile(r"^(?P<prefix>.+?)_\d+$")


def agent_prefix(agent: str) -> str:
    """An agent's name without its trailing ``_<number>``: ``adversary_0`` -> ``adversary``."""
    match = _NUMBERED.match(agent)
    return match.group("prefix") if match else agent


def _check_known(mapping: AgentMapping, agents: Sequence[str], key: str) -> None:
    for name, members in mapping.items():
        for agent in members:
            if agent not in agents:
                raise EnvSpecError(
                    f"{key}.{name}: expected agents of possible_agents {list(agents)}, "
                    f"got {agent!r}"
                )


def _default_behaviours(
    launcher: str, agents: Sequence[str], spaces_of: Callable[[str], tuple[spaces.Space, ...]]
) -> AgentMapping:
    groups: list[tuple[str, tuple[spaces.Space, ...], list[str]]] = []
    for agent in agents:
        prefix, agent_spaces = agent_prefix(agent), spaces_of(agent)
        for group_prefix, group_spaces, members in groups:
            if group_prefix == prefix and group_spaces == agent_spaces:
                members.append(agent)
                break
        else:
            groups.append((prefix, agent_spaces, [agent]))
    if len(groups) == 1:
        return {launcher: tuple(groups[0][2])}
    prefixes = [prefix for prefix, _, _ in groups]
    mapping: AgentMapping = {}
    for prefix, _, members in groups:
        suffix = prefix if prefixes.count(prefix) == 1 else members[0]
        mapping[f"{launcher}_{re.sub(r'[^A-Za-z0-9_.-]', '_', suffix)}"] = tuple(members)
    return mapping


def group_behaviours(
    launcher: str,
    agents: Sequence[str],
    spaces_of: Callable[[str], tuple[spaces.Space, ...]],
    behaviours: AgentMapping | None = None,
) -> AgentMapping:
    """Assigns every agent to a behaviour.

    Args:
        launcher: The launcher's name.
        agents: The env's possible_agents.
        spaces_of: An agent's (observation space, action space).
        behaviours: The spec's ``behaviors:`` mapping, or None for the default grouping.

    Returns:
        Behaviour name -> its agents, in possible_agents order within each behaviour.

    Raises:
        EnvSpecError: The mapping names an unknown agent, leaves one out, or puts agents of
            different spaces into one behaviour.
    """
    if behaviours is None:
        return _default_behaviours(launcher, agents, spaces_of)
    _check_known(behaviours, agents, "behaviors")
    listed = {agent for members in behaviours.values() for agent in members}
    missing = [agent for agent in agents if agent not in listed]
    if missing:
        raise EnvSpecError(
            f"behaviors: expected every agent of possible_agents in a behaviour, got none for "
            f"{missing[0]!r}" + (f" (and {missing[1:]})" if len(missing) > 1 else "")
        )
    mapping: AgentMapping = {}
    for name, members in behaviours.items():
        ordered = [agent for agent in agents if agent in members]
        first = spaces_of(ordered[0])
        for agent in ordered[1:]:
            if spaces_of(agent) != first:
                raise EnvSpecError(
                    f"behaviors.{name}: expected the spaces of {ordered[0]!r} "
                    f"(observation {first[0]}, action {first[1]}) for every agent, got "
                    f"observation {spaces_of(agent)[0]}, action {spaces_of(agent)[1]} for "
                    f"{agent!r}"
                )
        mapping[name] = tuple(ordered)
    return mapping


def team_numbers(
    agents: Sequence[str], behaviours: AgentMapping, teams: AgentMapping | None = None
) -> tuple[dict[str, int], int]:
    """Numbers the teams of one copy.

    Args:
        agents: The env's possible_agents.
        behaviours: Behaviour name -> agents, from :func:`group_behaviours`.
        teams: The spec's ``teams:`` mapping, or None for one team per behaviour.

    Returns:
        Agent -> team number (1, 2, ...; 0 for no team), and the number of teams.

    Raises:
        EnvSpecError: The mapping names an unknown agent.
    """
    if teams is None:
        teams = behaviours
    else:
        _check_known(teams, agents, "teams")
    numbers = dict.fromkeys(agents, 0)
    for number, members in enumerate(teams.values(), start=1):
        for agent in members:
            numbers[agent] = number
    return numbers, len(teams)
