"""The env spec: what a launcher serves, in YAML (or JSON) that needs no Python.

.. code-block:: yaml

    kind: gymnasium            # gymnasium, pettingzoo or factory
    id: HalfCheetah-v5         # gymnasium id ("module:Id" imports module first); for
                               # pettingzoo a module with parallel_env(), or "module:function"
    kwargs: {}                 # passed to gymnasium.make (the pettingzoo function, the factory)
    wrappers:                  # gymnasium only: applied in order; a name, or
      - more_sensor            # {name: ..., kwargs: {...}}
    copies: 1                  # copies per build, multiplied by mlagents-learn's --num-areas
    behaviors:                 # pettingzoo only, optional: behaviour name -> its agents
      Adversary: [adversary_0]
      Good: [agent_0, agent_1]
    teams: {}                  # pettingzoo only, optional: team name -> agents ({}: no teams)

A spec of kind ``factory`` names a Python function instead of an ``id``, and the agent areas
of one build instead of ``copies``:

.. code-block:: yaml

    kind: factory
    factory: mlagents_modelreg.envs.ball3d:make_ball3d   # "package.module:function"
    kwargs: {}                 # more keyword arguments of the function
    areas_per_build: 12        # num_areas of one build, multiplied by --num-areas

The function is called as ``factory(NAME, num_areas=areas_per_build * N, seed=SEED,
**kwargs)`` (NAME the launcher's, N mlagents-learn's ``--num-areas``, SEED its ``--seed``) and
returns a NEXT_STEP gymnasium VectorEnv or a
:class:`~mlagents_modelreg.host.behaviors.MultiBehaviorEnv`.

A key that does not belong to the spec's kind is refused, naming the file and the key. The
key ``behaviors:`` is spelled as in ML-Agents' trainer configs; the old spelling
``behaviours:`` still loads, with a FutureWarning naming the file.
"""

from __future__ import annotations

import os
import re
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from mlagents_modelreg.envs.wrappers import RENDERING_WRAPPERS

SPEC_ENV_VAR = "MLAGENTS_MODELREG_ENV_SPEC"
"""Environment variable with the spec file's path, set by the launchers."""
SPEC_SUFFIX = ".env.yaml"
"""A launcher ``envs/NAME`` reads its spec from ``envs/NAME.env.yaml``."""

KIND_KEYS: dict[str, tuple[str, ...]] = {
    "gymnasium": ("kind", "id", "kwargs", "wrappers", "copies"),
    "pettingzoo": ("kind", "id", "kwargs", "copies", "behaviors", "teams"),
    "factory": ("kind", "factory", "kwargs", "areas_per_build"),
}
"""The keys of each kind, in the order a spec file writes them."""
KINDS = tuple(KIND_KEYS)
SPEC_KEYS = tuple(dict.fromkeys(key for keys in KIND_KEYS.values() for key in keys))
"""Every key of any kind."""
FACTORY_ARGUMENTS = ("num_areas", "seed")
"""Keyword arguments the host passes to a factory; a spec's kwargs may not set them."""

_RENAMED_KEYS = {"behaviours": "behaviors"}
"""Old spelling -> spec key; the old spelling loads the same, with a FutureWarning."""
_IMPORT_PATH = re.compile(r"[A-Za-z_][\w.]*:[A-Za-z_][\w.]*")
_GROUP_NAME = re.compile(r"[A-Za-z0-9_.-]+")

AgentMapping = dict[str, tuple[str, ...]]
"""Group name -> agent names, in the order the spec lists them."""


class EnvSpecError(ValueError):
    """A malformed env spec; the message names the file and the key and quotes the bad value."""


@dataclass(frozen=True)
class WrapperSpec:
    """One wrapper of an env spec.

    Attributes:
        name: A name in :data:`mlagents_modelreg.envs.wrappers.WRAPPERS` or an import path
            ``"package.module:Class"``.
        kwargs: Keyword arguments of the wrapper.
    """

    name: str
    kwargs: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def from_value(cls, value: object, *, where: str) -> WrapperSpec:
        """Reads a ``wrappers`` entry: a name, or a mapping with ``name`` and ``kwargs``.

        Args:
            value: The entry.
            where: The spec's source and entry, for error messages.

        Returns:
            The wrapper spec.

        Raises:
            EnvSpecError: The entry is malformed.
        """
        if isinstance(value, str) and value:
            return cls(value)
        if isinstance(value, Mapping) and set(value) <= {"name", "kwargs"}:
            name, kwargs = value.get("name"), value.get("kwargs", {})
            if isinstance(name, str) and name and isinstance(kwargs, Mapping):
                return cls(name, dict(kwargs))
        raise EnvSpecError(
            f"{where}: expected a wrapper name or {{name: ..., kwargs: {{...}}}}, got {value!r}"
        )

    def to_value(self) -> str | dict[str, Any]:
        """The entry as a spec file writes it."""
        if not self.kwargs:
            return self.name
        return {"name": self.name, "kwargs": dict(self.kwargs)}


@dataclass(frozen=True)
class EnvSpec:
    """What a launcher serves. See the module docstring for the file format.

    Attributes:
        id: (gymnasium) a gymnasium id; (pettingzoo) a module with ``parallel_env`` or
            "module:function"; "" for kind factory.
        kind: "gymnasium", "pettingzoo" or "factory".
        kwargs: Arguments of ``gymnasium.make`` (of the pettingzoo function, of the factory).
        wrappers: Wrappers applied in order (gymnasium only).
        copies: Environment copies per build (gymnasium, pettingzoo); mlagents-learn's
            num_areas multiplies them.
        behaviours: (pettingzoo) Behaviour name -> agents; None for the default grouping.
        teams: (pettingzoo) Team name -> agents; None for one team per behaviour.
        factory: (factory) The function's import path, "package.module:function".
        areas_per_build: (factory) Agent areas of one build; num_areas multiplies them.
    """

    id: str = ""
    kind: str = "gymnasium"
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    wrappers: tuple[WrapperSpec, ...] = ()
    copies: int = 1
    behaviours: AgentMapping | None = None
    teams: AgentMapping | None = None
    factory: str = ""
    areas_per_build: int = 1

    @classmethod
    def from_dict(cls, data: object, *, source: str = "env spec") -> EnvSpec:
        """Validates a parsed spec.

        Args:
            data: The parsed YAML/JSON.
            source: Where it came from, for error messages.

        Returns:
            The spec.

        Raises:
            EnvSpecError: A key is unknown, missing or not of the spec's kind, or a value is
                malformed.
        """
        if not isinstance(data, Mapping):
            raise EnvSpecError(f"{source}: expected a mapping of {list(SPEC_KEYS)}, got {data!r}")
        data = _renamed_keys(data, source)
        unknown = sorted(str(key) for key in set(data) - set(SPEC_KEYS))
        if unknown:
            raise EnvSpecError(
                f"{source}: expected the keys {list(SPEC_KEYS)}, got unknown keys {unknown}"
            )
        kind = data.get("kind", "gymnasium")
        if kind not in KINDS:
            raise EnvSpecError(f"{source}: kind: expected one of {list(KINDS)}, got {kind!r}")
        _check_keys_of_kind(data, kind, source)
        kwargs = _kwargs(data.get("kwargs"), kind, source)
        if kind == "factory":
            return cls(
                kind=kind,
                kwargs=kwargs,
                factory=_import_path(data.get("factory"), source),
                areas_per_build=_count(data, "areas_per_build", source),
            )
        env_id = data.get("id")
        if not isinstance(env_id, str) or not env_id.strip():
            raise EnvSpecError(f"{source}: id: expected a non-empty string, got {env_id!r}")
        entries = data.get("wrappers") or []
        if not isinstance(entries, Sequence) or isinstance(entries, str):
            raise EnvSpecError(f"{source}: wrappers: expected a list, got {entries!r}")
        wrappers = tuple(
            WrapperSpec.from_value(entry, where=f"{source}: wrappers[{i}]")
            for i, entry in enumerate(entries)
        )
        behaviours, teams = (_agent_mapping(data, key, source) for key in ("behaviors", "teams"))
        copies = _count(data, "copies", source)
        return cls(env_id, kind, kwargs, wrappers, copies, behaviours, teams)

    def to_dict(self) -> dict[str, Any]:
        """The spec as a spec file writes it: the keys of its kind."""
        values: dict[str, Any] = {
            "kind": self.kind,
            "id": self.id,
            "factory": self.factory,
            "kwargs": dict(self.kwargs),
            "wrappers": [w.to_value() for w in self.wrappers],
            "copies": self.copies,
            "areas_per_build": self.areas_per_build,
            "behaviors": _mapping_value(self.behaviours),
            "teams": _mapping_value(self.teams),
        }
        return {key: values[key] for key in KIND_KEYS[self.kind] if values[key] is not None}

    def summary(self) -> str:
        """One line: kind, id (or factory) and wrappers."""
        if self.kind == "factory":
            return f"factory {self.factory}"
        wrappers = "".join(f" + {w.name}" for w in self.wrappers)
        return f"{self.kind} {self.id}{wrappers}"

    @property
    def per_build(self) -> int:
        """Copies (areas, for kind factory) of one build; the trainer's num_areas multiplies it."""
        return self.areas_per_build if self.kind == "factory" else self.copies

    @property
    def renders(self) -> bool:
        """Whether a wrapper observes rendered frames."""
        return any(w.name in RENDERING_WRAPPERS for w in self.wrappers)


def _mapping_value(mapping: AgentMapping | None) -> dict[str, list[str]] | None:
    return None if mapping is None else {name: list(agents) for name, agents in mapping.items()}


def _check_keys_of_kind(data: Mapping[Any, Any], kind: str, source: str) -> None:
    """Refuses a key of another kind; null counts as absent, and so does ``wrappers: []``.

    Raises:
        EnvSpecError: Naming the first such key and the kinds it belongs to.
    """
    for key in SPEC_KEYS:
        value = data.get(key)
        absent = value is None or (key == "wrappers" and value == [])  # older pettingzoo specs
        if key in KIND_KEYS[kind] or absent:
            continue
        kinds = " or ".join(k for k, keys in KIND_KEYS.items() if key in keys)
        raise EnvSpecError(f"{source}: {key}: expected only with kind {kinds}, got kind {kind!r}")


def _kwargs(value: object, kind: str, source: str) -> dict[str, Any]:
    kwargs = value or {}
    if not isinstance(kwargs, Mapping) or not all(isinstance(k, str) for k in kwargs):
        raise EnvSpecError(f"{source}: kwargs: expected a mapping with string keys, got {kwargs!r}")
    reserved = sorted(set(kwargs) & set(FACTORY_ARGUMENTS))
    if kind == "factory" and reserved:
        raise EnvSpecError(
            f"{source}: kwargs: expected no {' or '.join(map(repr, FACTORY_ARGUMENTS))} with kind "
            f"factory (the host passes them), got {reserved}"
        )
    return dict(kwargs)


def _import_path(value: object, source: str) -> str:
    if not isinstance(value, str) or not _IMPORT_PATH.fullmatch(value):
        raise EnvSpecError(
            f"{source}: factory: expected an import path 'package.module:function', got {value!r}"
        )
    return value


def _count(data: Mapping[Any, Any], key: str, source: str) -> int:
    value = data.get(key, 1)
    if not isinstance(value, int) or isinstance(value, bool) or value < 1:
        raise EnvSpecError(f"{source}: {key}: expected an integer >= 1, got {value!r}")
    return value


def _agent_mapping(data: Mapping[Any, Any], key: str, source: str) -> AgentMapping | None:
    value = data.get(key)
    return None if value is None else parse_agent_mapping(value, key=key, source=source)


def parse_agent_mapping(value: object, *, key: str, source: str) -> AgentMapping:
    """Checks the shape of a spec's ``behaviors:`` or ``teams:`` value.

    Args:
        value: The parsed YAML value.
        key: The spec key, for error messages.
        source: The spec's source, for error messages.

    Returns:
        Group name -> agent names.

    Raises:
        EnvSpecError: It is not a mapping of names to non-empty lists of distinct agent names.
    """
    if not isinstance(value, Mapping):
        raise EnvSpecError(
            f"{source}: {key}: expected a mapping of names to lists of agents, got {value!r}"
        )
    mapping: AgentMapping = {}
    seen: dict[str, str] = {}
    for name, agents in value.items():
        where = f"{source}: {key}.{name}"
        if not isinstance(name, str) or not _GROUP_NAME.fullmatch(name):
            raise EnvSpecError(
                f"{source}: {key}: expected names of letters, digits, '_', '.' and '-', "
                f"got {name!r}"
            )
        if (
            not isinstance(agents, Sequence)
            or isinstance(agents, str)
            or not agents
            or not all(isinstance(a, str) and a for a in agents)
        ):
            raise EnvSpecError(f"{where}: expected a non-empty list of agent names, got {agents!r}")
        for agent in agents:
            if agent in seen:
                raise EnvSpecError(
                    f"{where}: expected each agent in one entry only, got {agent!r}, which is "
                    f"already in {key}.{seen[agent]}"
                )
            seen[agent] = name
        mapping[name] = tuple(agents)
    return mapping


def _renamed_keys(data: Mapping[Any, Any], source: str) -> Mapping[Any, Any]:
    """The spec with old key spellings (``behaviours:``) renamed, warning once per file.

    Raises:
        EnvSpecError: The spec has both a key and its old spelling.
    """
    renamed = [old for old in _RENAMED_KEYS if old in data]
    if not renamed:
        return data
    data = dict(data)
    for old in renamed:
        new = _RENAMED_KEYS[old]
        if new in data:
            raise EnvSpecError(
                f"{source}: {new}: expected either '{new}:' or its old spelling '{old}:', "
                f"got both keys"
            )
        warnings.warn(
            f"{source}: the key '{old}:' is deprecated; rename it to '{new}:' "
            "(as ML-Agents spells it)",
            FutureWarning,
            stacklevel=3,
        )
        data[new] = data.pop(old)
    return data


def load_spec(path: str | os.PathLike[str]) -> EnvSpec:
    """Reads and validates a spec file.

    Args:
        path: A YAML or JSON file.

    Returns:
        The spec.

    Raises:
        EnvSpecError: The file is missing, not YAML, or not a valid spec.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as error:
        raise EnvSpecError(f"env spec {str(path)!r} cannot be read: {error.strerror}") from error
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise EnvSpecError(f"{path}: expected valid YAML, got a parse error: {error}") from error
    return EnvSpec.from_dict(data, source=str(path))


def spec_path_for(launcher: str | os.PathLike[str]) -> Path:
    """The spec file beside a launcher: ``envs/NAME`` -> ``envs/NAME.env.yaml``."""
    launcher = Path(launcher)
    return launcher.with_name(launcher.name + SPEC_SUFFIX)
