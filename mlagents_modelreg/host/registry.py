"""Launcher names mapped to the factories of the vector environments they serve.

A factory is called as ``factory(name, *, num_areas=..., seed=...)`` and returns a
``gymnasium.vector.VectorEnv`` with one slot per agent (served as the behaviour ``name``), or a
:class:`~mlagents_modelreg.host.behaviors.MultiBehaviorEnv` that names its behaviours. It may
be a callable or a ``"package.module:function"`` string, imported on first use so that
registering costs nothing.

``num_areas`` follows Unity: a build holds ``areas_per_build`` agent areas (3DBall: 12), and the
trainer's ``--num-areas N`` asks for N copies of them, so the factory gets
``areas_per_build * max(1, N)`` slots.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

from gymnasium.vector import VectorEnv

from mlagents_modelreg.host.behaviors import MultiBehaviorEnv
from mlagents_modelreg.host.errors import HostError

EnvFactory = Callable[..., VectorEnv | MultiBehaviorEnv]


@dataclass(frozen=True)
class _Entry:
    factory: EnvFactory | str
    areas_per_build: int


_REGISTRY: dict[str, _Entry] = {}


def register_env(name: str, factory: EnvFactory | str, *, areas_per_build: int = 1) -> None:
    """Registers (or replaces) the factory behind a launcher name.

    Args:
        name: Launcher name, which is also the behaviour name.
        factory: Callable or ``"package.module:function"``.
        areas_per_build: Slots of one "build", multiplied by the trainer's num_areas.

    Raises:
        ValueError: areas_per_build is below 1.
    """
    if areas_per_build < 1:
        raise ValueError(f"areas_per_build: expected at least 1, got {areas_per_build!r}")
    _REGISTRY[name] = _Entry(factory, areas_per_build)


def registered_names() -> list[str]:
    """The registered launcher names, sorted."""
    return sorted(_REGISTRY)


def resolve_factory(spec: EnvFactory | str) -> EnvFactory:
    """Imports a ``"package.module:function"`` factory; returns callables unchanged.

    Args:
        spec: The factory or its import path.

    Returns:
        The callable.

    Raises:
        HostError: The path is malformed or cannot be imported.
    """
    if callable(spec):
        return spec
    module_name, _, attribute = spec.partition(":")
    if not module_name or not attribute:
        raise HostError(f"env factory: expected 'package.module:function', got {spec!r}")
    try:
        target: object = importlib.import_module(module_name)
        for part in attribute.split("."):
            target = getattr(target, part)
    except (ImportError, AttributeError) as error:
        raise HostError(f"env factory {spec!r} cannot be imported: {error}") from error
    if not callable(target):
        raise HostError(f"env factory {spec!r}: expected a callable, got a {type(target).__name__}")
    return target


def make_env(name: str, *, num_areas: int, seed: int | None) -> VectorEnv | MultiBehaviorEnv:
    """Builds the env registered under a launcher name.

    Args:
        name: Launcher name.
        num_areas: The trainer's num_areas (rl_initialization_input; 0 means 1).
        seed: Seed for the env (the host also passes it to the first reset).

    Returns:
        The env, built with ``areas_per_build * max(1, num_areas)`` slots (or copies).

    Raises:
        HostError: The name is not registered or the factory cannot be imported.
    """
    entry = _REGISTRY.get(name)
    if entry is None:
        known = ", ".join(registered_names()) or "none"
        raise HostError(
            f"environment name: expected a registered one (registered: {known}), got {name!r}"
        )
    factory = resolve_factory(entry.factory)
    return factory(name, num_areas=entry.areas_per_build * max(1, num_areas), seed=seed)


_BALL3D = "mlagents_modelreg.envs.ball3d:make_ball3d"
register_env("3DBall", _BALL3D, areas_per_build=12)
register_env("3DBallHard", _BALL3D, areas_per_build=12)
