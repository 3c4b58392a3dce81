"""Any gymnasium (or PettingZoo parallel) environment, served to mlagents-learn from a spec file.

An env spec says which environment a launcher serves, in YAML (or JSON) that needs no Python:

.. code-block:: yaml

    kind: gymnasium            # or pettingzoo
    id: HalfCheetah-v5         # gymnasium id ("module:Id" imports module first); for
                               # pettingzoo a module with parallel_env(), or "module:function"
    kwargs: {}                 # passed to gymnasium.make (or the pettingzoo function)
    wrappers:                  # applied in order; a name, or {name: ..., kwargs: {...}}
      - more_sensor
    copies: 1                  # copies per build, multiplied by mlagents-learn's --num-areas
    behaviors:                 # pettingzoo only, optional: behaviour name -> its agents
      Adversary: [adversary_0]
      Good: [agent_0, agent_1]
    teams: {}                  # pettingzoo only, optional: team name -> agents ({}: no teams)

The launcher ``envs/NAME`` (written by :mod:`mlagents_modelreg.envs.make_launcher`) runs the
environment host with :func:`make_from_spec` as factory and ``MLAGENTS_MODELREG_ENV_SPEC``
pointing at ``envs/NAME.env.yaml``. The host gets a ``SyncVectorEnv`` (autoreset NEXT_STEP)
of ``copies * num_areas`` copies, one agent each; for PettingZoo a
:class:`~mlagents_modelreg.envs.pettingzoo_env.PettingZooBehaviors` of as many copies, with one
behaviour per group of agents (see :mod:`mlagents_modelreg.envs.pettingzoo_groups` for the
default grouping, ``behaviors:`` and ``teams:``). Its first reset passes the trainer's seed,
which seeds copy i with ``seed + i``.
The key ``behaviors:`` is spelled as in ML-Agents' trainer configs; the old spelling
``behaviours:`` still loads, with a FutureWarning naming the file.
gymnasium's truncation (e.g. the TimeLimit that gymnasium.make adds) reaches the trainer as a
max-step interruption, termination as the end of the episode.

Problems the host would only meet later are raised at launch, as HostError naming the
behaviour: an unknown id (with close matches), a missing optional package (dm_control,
pygame, a headless OpenGL library for MuJoCo), a wrapper that does not apply, a space the host
cannot map (Dict, Discrete observations, ...).
"""

from __future__ import annotations

import difflib
import importlib
import importlib.machinery
import importlib.util
import os
import pkgutil
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml
from gymnasium.vector import AutoresetMode, SyncVectorEnv, VectorEnv

from mlagents_modelreg.envs.pettingzoo_groups import AgentMapping, parse_agent_mapping
from mlagents_modelreg.envs.rendering import (
    RenderingUnavailableError,
    choose_mujoco_gl,
    require_mujoco_gl,
    use_headless_pygame,
)
from mlagents_modelreg.envs.spec_errors import EnvSpecError
from mlagents_modelreg.envs.wrappers import RENDERING_WRAPPERS, WRAPPERS
from mlagents_modelreg.host.behaviors import MultiBehaviorEnv
from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.spaces import BehaviorAdapter

SPEC_ENV_VAR = "MLAGENTS_MODELREG_ENV_SPEC"
"""Environment variable with the spec file's path, set by the launchers."""
SPEC_SUFFIX = ".env.yaml"
"""A launcher ``envs/NAME`` reads its spec from ``envs/NAME.env.yaml``."""
KINDS = ("gymnasium", "pettingzoo")
DM_CONTROL_PREFIX = "dm_control/"

_SPEC_KEYS = ("kind", "id", "kwargs", "wrappers", "copies", "behaviors", "teams")
_PETTINGZOO_FIELDS = {"behaviors": "behaviours", "teams": "teams"}
"""Spec key -> EnvSpec attribute."""
_RENAMED_KEYS = {"behaviours": "behaviors"}
"""Old spelling -> spec key; the old spelling loads the same, with a FutureWarning."""
_INSTALL_HINTS = {
    "pygame": "pip install pygame",
    "dm_control": "pip install dm_control",
    "mujoco": "pip install mujoco",
    "imageio": "pip install imageio",
    "pymunk": "pip install pymunk",
    "Box2D": "pip install box2d",
}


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
        id: gymnasium id, or (pettingzoo) a module with ``parallel_env`` or "module:function".
        kind: "gymnasium" or "pettingzoo".
        kwargs: Arguments of ``gymnasium.make`` (or of the pettingzoo function).
        wrappers: Wrappers applied in order (gymnasium only).
        copies: Environment copies per build; mlagents-learn's num_areas multiplies them.
        behaviours: (pettingzoo) Behaviour name -> agents; None for the default grouping.
        teams: (pettingzoo) Team name -> agents; None for one team per behaviour.
    """

    id: str
    kind: str = "gymnasium"
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    wrappers: tuple[WrapperSpec, ...] = ()
    copies: int = 1
    behaviours: AgentMapping | None = None
    teams: AgentMapping | None = None

    @classmethod
    def from_dict(cls, data: object, *, source: str = "env spec") -> EnvSpec:
        """Validates a parsed spec.

        Args:
            data: The parsed YAML/JSON.
            source: Where it came from, for error messages.

        Returns:
            The spec.

        Raises:
            EnvSpecError: A key is unknown or missing, or a value is malformed.
        """
        if not isinstance(data, Mapping):
            raise EnvSpecError(f"{source}: expected a mapping of {list(_SPEC_KEYS)}, got {data!r}")
        data = _renamed_keys(data, source)
        unknown = sorted(set(data) - set(_SPEC_KEYS))
        if unknown:
            raise EnvSpecError(
                f"{source}: expected the keys {list(_SPEC_KEYS)}, got unknown keys {unknown}"
            )
        kind = data.get("kind", "gymnasium")
        if kind not in KINDS:
            raise EnvSpecError(f"{source}: kind: expected one of {list(KINDS)}, got {kind!r}")
        env_id = data.get("id")
        if not isinstance(env_id, str) or not env_id.strip():
            raise EnvSpecError(f"{source}: id: expected a non-empty string, got {env_id!r}")
        kwargs = data.get("kwargs") or {}
        if not isinstance(kwargs, Mapping) or not all(isinstance(k, str) for k in kwargs):
            raise EnvSpecError(
                f"{source}: kwargs: expected a mapping with string keys, got {kwargs!r}"
            )
        entries = data.get("wrappers") or []
        if not isinstance(entries, Sequence) or isinstance(entries, str):
            raise EnvSpecError(f"{source}: wrappers: expected a list, got {entries!r}")
        wrappers = tuple(
            WrapperSpec.from_value(entry, where=f"{source}: wrappers[{i}]")
            for i, entry in enumerate(entries)
        )
        if wrappers and kind != "gymnasium":
            raise EnvSpecError(
                f"{source}: wrappers: expected only with kind gymnasium, got kind {kind!r}"
            )
        copies = data.get("copies", 1)
        if not isinstance(copies, int) or isinstance(copies, bool) or copies < 1:
            raise EnvSpecError(f"{source}: copies: expected an integer >= 1, got {copies!r}")
        mappings: dict[str, AgentMapping | None] = {}
        for key, attribute in _PETTINGZOO_FIELDS.items():
            if data.get(key) is None:
                mappings[attribute] = None
            elif kind != "pettingzoo":
                raise EnvSpecError(
                    f"{source}: {key}: expected only with kind pettingzoo, got kind {kind!r}"
                )
            else:
                mappings[attribute] = parse_agent_mapping(data[key], key=key, source=source)
        return cls(env_id, kind, dict(kwargs), wrappers, copies, **mappings)

    def to_dict(self) -> dict[str, Any]:
        """The spec as a spec file writes it."""
        data: dict[str, Any] = {
            "kind": self.kind,
            "id": self.id,
            "kwargs": dict(self.kwargs),
            "wrappers": [w.to_value() for w in self.wrappers],
            "copies": self.copies,
        }
        for key, attribute in _PETTINGZOO_FIELDS.items():
            mapping = getattr(self, attribute)
            if mapping is not None:
                data[key] = {name: list(agents) for name, agents in mapping.items()}
        return data

    def summary(self) -> str:
        """One line: kind, id and wrappers."""
        wrappers = "".join(f" + {w.name}" for w in self.wrappers)
        return f"{self.kind} {self.id}{wrappers}"

    @property
    def renders(self) -> bool:
        """Whether a wrapper observes rendered frames."""
        return any(w.name in RENDERING_WRAPPERS for w in self.wrappers)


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


def _import_target(path: str, what: str) -> Any:
    try:
        return pkgutil.resolve_name(path)
    except ModuleNotFoundError:
        raise  # a missing package: make_vector_env names it with an install hint
    except (ImportError, AttributeError, ValueError) as error:
        raise EnvSpecError(f"{what} {path!r} cannot be imported: {error}") from error


def _resolve_wrapper(name: str) -> Callable[..., gym.Env]:
    if name in WRAPPERS:
        return WRAPPERS[name]
    if ":" not in name:
        raise EnvSpecError(
            f"wrappers: expected one of {sorted(WRAPPERS)} or an import path "
            f"'package.module:Class', got {name!r}"
        )
    return _import_target(name, "wrapper")


def _unknown_id_message(env_id: str, error: Exception) -> str:
    registered_id = env_id.rpartition(":")[2]  # "module:Id" imports module, then makes Id
    matches = difflib.get_close_matches(registered_id, list(gym.registry), n=5, cutoff=0.6)
    close = f"close matches: {', '.join(matches)}; " if matches else ""
    return f"id: expected a registered gymnasium id, got {env_id!r} ({close}{error})"


def make_env(spec: EnvSpec) -> gym.Env:
    """Makes one copy of a gymnasium spec's environment, wrappers applied.

    Args:
        spec: A spec of kind "gymnasium".

    Returns:
        The wrapped env.

    Raises:
        EnvSpecError: The spec is not of kind gymnasium, or a wrapper cannot be found.
        gymnasium.error.Error, ModuleNotFoundError, ...: As gymnasium.make or a wrapper raise
            them (:func:`make_vector_env` words them for the user).
    """
    if spec.kind != "gymnasium":
        raise EnvSpecError(f"make_env: expected a spec of kind gymnasium, got kind {spec.kind!r}")
    wrappers = [(w, _resolve_wrapper(w.name)) for w in spec.wrappers]
    kwargs = dict(spec.kwargs)
    if spec.renders:
        kwargs.setdefault("render_mode", "rgb_array")
    if kwargs.get("render_mode") is not None:
        use_headless_pygame()
        choose_mujoco_gl()
    if spec.id.startswith(DM_CONTROL_PREFIX):
        importlib.import_module("mlagents_modelreg.envs.dm_control_env")
    env = gym.make(spec.id, **kwargs)
    if kwargs.get("render_mode") is not None and hasattr(env.unwrapped, "model"):
        require_mujoco_gl(f"gymnasium id {spec.id!r}")
    for wrapper, make_wrapper in wrappers:
        try:
            env = make_wrapper(env, **wrapper.kwargs)
        except (TypeError, ValueError) as error:
            env.close()
            raise EnvSpecError(f"wrapper {wrapper.name!r}: {error}") from error
    return env


def _make_pettingzoo(spec: EnvSpec, copies: int, launcher: str) -> MultiBehaviorEnv:
    from mlagents_modelreg.envs.pettingzoo_env import PettingZooBehaviors

    path = spec.id if ":" in spec.id else f"{spec.id}:parallel_env"
    make_parallel = _import_target(path, "pettingzoo env")
    if not callable(make_parallel):
        raise EnvSpecError(
            f"pettingzoo env {path!r}: expected a callable, got a {type(make_parallel).__name__}"
        )
    use_headless_pygame()
    kwargs = dict(spec.kwargs)
    return PettingZooBehaviors(
        launcher,
        [lambda: make_parallel(**kwargs) for _ in range(copies)],
        behaviours=spec.behaviours,
        teams=spec.teams,
    )


def served_behaviors(behavior: str, env: VectorEnv | MultiBehaviorEnv) -> list[BehaviorAdapter]:
    """How the host maps an env: one adapter per behaviour.

    Args:
        behavior: The launcher's name (a VectorEnv's behaviour name).
        env: The env.

    Returns:
        The adapters, in the order the trainer is told about the behaviours.

    Raises:
        HostError: The host cannot serve the env.
    """
    if isinstance(env, MultiBehaviorEnv):
        return [BehaviorAdapter.from_spaces(b) for b in env.behaviors]
    return [BehaviorAdapter.from_env(behavior, env)]


def make_vector_env(spec: EnvSpec, *, copies: int, behavior: str) -> VectorEnv | MultiBehaviorEnv:
    """Makes the env that the host serves, and checks that the host can map it.

    Args:
        spec: The env spec.
        copies: Number of environment copies.
        behavior: The launcher's (behaviour) name.

    Returns:
        gymnasium: a NEXT_STEP vector env of ``copies`` slots. PettingZoo: a
        :class:`~mlagents_modelreg.envs.pettingzoo_env.PettingZooBehaviors` of ``copies``
        copies.

    Raises:
        HostError: The env cannot be made or served; the message says why and how to fix it.
    """
    where = f"behaviour {behavior!r} ({spec.summary()})"
    try:
        if spec.kind == "pettingzoo":
            env: VectorEnv | MultiBehaviorEnv = _make_pettingzoo(spec, copies, behavior)
        else:
            env = SyncVectorEnv(
                [lambda: make_env(spec) for _ in range(copies)],
                autoreset_mode=AutoresetMode.NEXT_STEP,
            )
    except (gym.error.NameNotFound, gym.error.VersionNotFound, gym.error.NamespaceNotFound) as e:
        raise HostError(f"{where}: {_unknown_id_message(spec.id, e)}") from e
    except gym.error.DependencyNotInstalled as error:
        raise HostError(f"{where}: a dependency is not installed: {error}") from error
    except ModuleNotFoundError as error:
        hint = _INSTALL_HINTS.get((error.name or "").split(".")[0], f"pip install {error.name}")
        raise HostError(
            f"{where}: needs the Python package {error.name!r}, which is not installed ({hint})"
        ) from error
    except (EnvSpecError, RenderingUnavailableError) as error:
        raise HostError(f"{where}: {error}") from error
    try:
        served_behaviors(behavior, env)
    except HostError as error:
        env.close()
        raise HostError(
            f"{error} ({spec.summary()}); the host serves rank-1 Box (vector) and rank-3 Box "
            "(H, W, C image) observations and Tuples of them: add a wrapper that maps the "
            "observation, e.g. 'gymnasium.wrappers:FlattenObservation'"
        ) from None
    return env


def make_from_spec(name: str, *, num_areas: int, seed: int | None) -> VectorEnv | MultiBehaviorEnv:
    """The host's factory for spec launchers: reads the spec named by MLAGENTS_MODELREG_ENV_SPEC.

    Args:
        name: Launcher (behaviour) name.
        num_areas: The trainer's num_areas; the env gets ``num_areas * spec.copies`` copies.
        seed: Unused here: the host seeds the env at its first reset.

    Returns:
        The env.

    Raises:
        HostError: The variable is unset, the spec is invalid, or the env cannot be made.
    """
    path = os.environ.get(SPEC_ENV_VAR)
    if not path:
        raise HostError(
            f"behaviour {name!r}: {SPEC_ENV_VAR} is not set; start the env through its launcher "
            f"envs/{name}, which points it at envs/{name}{SPEC_SUFFIX}"
        )
    try:
        spec = load_spec(path)
    except EnvSpecError as error:
        raise HostError(f"behaviour {name!r}: {error}") from None
    return make_vector_env(spec, copies=spec.copies * max(1, num_areas), behavior=name)
