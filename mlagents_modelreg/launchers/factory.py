"""The env an env spec describes, built as the host serves it.

The launcher ``envs/NAME`` (written by :mod:`mlagents_modelreg.launchers.make_launcher`) runs
the environment host with :func:`make_from_spec` as factory and ``MLAGENTS_MODELREG_ENV_SPEC``
pointing at ``envs/NAME.env.yaml``. For mlagents-learn's ``--num-areas N`` the host gets:

* kind gymnasium: a ``SyncVectorEnv`` (autoreset NEXT_STEP) of ``copies * N`` copies, one
  agent each;
* kind pettingzoo: a :class:`~mlagents_modelreg.envs.pettingzoo_env.PettingZooBehaviors` of as
  many copies, with one behaviour per group of agents (see
  :mod:`mlagents_modelreg.launchers.pettingzoo_groups`);
* kind factory: what ``factory(NAME, num_areas=areas_per_build * N, seed=SEED, **kwargs)``
  returns.

The first reset passes the trainer's seed, which seeds gymnasium and PettingZoo copy i with
``seed + i``. gymnasium's truncation (e.g. the TimeLimit that gymnasium.make adds) reaches the
trainer as a max-step interruption, termination as the end of the episode.

Problems the host would only meet later are raised at launch, as HostError naming the
behaviour: an unknown id (with close matches), a missing optional package (dm_control,
pygame, a headless OpenGL library for MuJoCo), a wrapper that does not apply, a space the host
cannot map (Dict, Discrete observations, ...).
"""

from __future__ import annotations

import difflib
import importlib
import os
import pkgutil
from collections.abc import Callable
from pathlib import Path
from typing import Any, cast

import gymnasium as gym
from gymnasium.vector import AutoresetMode, SyncVectorEnv, VectorEnv

from mlagents_modelreg.envs.rendering import (
    RenderingUnavailableError,
    choose_mujoco_gl,
    require_mujoco_gl,
    use_headless_pygame,
)
from mlagents_modelreg.envs.wrappers import WRAPPERS
from mlagents_modelreg.host.behaviors import MultiBehaviorEnv
from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.mapping import serve_as_behaviors
from mlagents_modelreg.launchers.spec import (
    SPEC_ENV_VAR,
    SPEC_SUFFIX,
    EnvSpec,
    EnvSpecError,
    load_spec,
    spec_path_for,
)

DM_CONTROL_PREFIX = "dm_control/"
_INSTALL_HINTS = {
    "pygame": "pip install pygame",
    "dm_control": "pip install dm_control",
    "mujoco": "pip install mujoco",
    "imageio": "pip install imageio",
    "pymunk": "pip install pymunk",
    "Box2D": "pip install box2d",
}

BuiltEnv = VectorEnv | MultiBehaviorEnv
"""What the host serves: a NEXT_STEP VectorEnv or a MultiBehaviorEnv."""


def _import_target(path: str, what: str) -> Any:
    try:
        return pkgutil.resolve_name(path)
    except ModuleNotFoundError:
        raise  # a missing package: make_vector_env names it with an install hint
    except (ImportError, AttributeError, ValueError) as error:
        raise EnvSpecError(f"{what} {path!r} cannot be imported: {error}") from error


def _import_callable(path: str, what: str) -> Callable[..., Any]:
    target = _import_target(path, what)
    if not callable(target):
        raise EnvSpecError(f"{what} {path!r}: expected a callable, got a {type(target).__name__}")
    return target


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
    make_parallel = _import_callable(path, "pettingzoo env")
    use_headless_pygame()
    kwargs = dict(spec.kwargs)
    return PettingZooBehaviors(
        launcher,
        [lambda: make_parallel(**kwargs) for _ in range(copies)],
        behaviours=spec.behaviours,
        teams=spec.teams,
    )


def _make_with_factory(spec: EnvSpec, areas: int, launcher: str, seed: int | None) -> object:
    factory = _import_callable(spec.factory, "factory")
    try:
        return factory(launcher, num_areas=areas, seed=seed, **spec.kwargs)
    except (TypeError, ValueError) as error:
        raise EnvSpecError(
            f"factory {spec.factory!r} raised {type(error).__name__}: {error}"
        ) from error


def _build(spec: EnvSpec, copies: int, behavior: str, seed: int | None) -> object:
    if spec.kind == "pettingzoo":
        return _make_pettingzoo(spec, copies, behavior)
    if spec.kind == "factory":
        return _make_with_factory(spec, copies, behavior, seed)
    return SyncVectorEnv(
        [lambda: make_env(spec) for _ in range(copies)],
        autoreset_mode=AutoresetMode.NEXT_STEP,
    )


def make_vector_env(
    spec: EnvSpec, *, copies: int, behavior: str, seed: int | None = None
) -> BuiltEnv:
    """Makes the env that the host serves, and checks that the host can map it.

    Args:
        spec: The env spec.
        copies: Number of environment copies (for kind factory: the ``num_areas`` passed).
        behavior: The launcher's (behaviour) name.
        seed: The trainer's seed, passed to a factory (gymnasium and PettingZoo envs are
            seeded by the host's first reset).

    Returns:
        gymnasium: a NEXT_STEP vector env of ``copies`` slots. PettingZoo: a
        :class:`~mlagents_modelreg.envs.pettingzoo_env.PettingZooBehaviors` of ``copies``
        copies. factory: what the factory returned.

    Raises:
        HostError: The env cannot be made or served; the message says why and how to fix it.
    """
    where = f"behaviour {behavior!r} ({spec.summary()})"
    try:
        env = _build(spec, copies, behavior, seed)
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
        serve_as_behaviors(behavior, env)  # closes the env when it cannot be served
    except HostError as error:
        if spec.kind == "factory":  # the factory's own env: the spaces hint would mislead
            raise HostError(f"{error} ({spec.summary()})") from None
        wrapper_hint = (
            ": add a wrapper that maps the observation, e.g. "
            "'gymnasium.wrappers:FlattenObservation'"
            if spec.kind == "gymnasium"
            else ""
        )
        raise HostError(
            f"{error} ({spec.summary()}); the host serves rank-1 Box (vector) and rank-3 Box "
            f"(H, W, C image) observations and Tuples of them{wrapper_hint}"
        ) from None
    return cast(BuiltEnv, env)


def make_for_launcher(
    launcher: str | os.PathLike[str], *, num_areas: int = 1, seed: int | None = None
) -> BuiltEnv:
    """Builds in this process the env that a launcher serves, from the spec beside it.

    Args:
        launcher: The launcher ``envs/NAME``; its spec is ``envs/NAME.env.yaml``.
        num_areas: The trainer's num_areas (0 means 1).
        seed: The trainer's seed.

    Returns:
        The env, as the host gets it.

    Raises:
        EnvSpecError: The spec is missing or invalid.
        HostError: The env cannot be made or served.
    """
    spec = load_spec(spec_path_for(launcher))
    name = Path(launcher).name
    return make_vector_env(
        spec, copies=spec.per_build * max(1, num_areas), behavior=name, seed=seed
    )


def make_from_spec(name: str, *, num_areas: int, seed: int | None) -> BuiltEnv:
    """The host's factory for spec launchers: reads the spec named by MLAGENTS_MODELREG_ENV_SPEC.

    Args:
        name: Launcher (behaviour) name.
        num_areas: The trainer's num_areas; the env gets ``num_areas * spec.copies`` copies
            (``num_areas * spec.areas_per_build`` areas for kind factory).
        seed: The trainer's seed, passed to a factory (the host also seeds the first reset).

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
    return make_vector_env(
        spec, copies=spec.per_build * max(1, num_areas), behavior=name, seed=seed
    )
