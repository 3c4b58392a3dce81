"""The env factory behind the host's ``--factory package.module:function``.

A factory is called as ``factory(name, *, num_areas=..., seed=...)`` and returns a
``gymnasium.vector.VectorEnv`` with one slot per agent (served as the behaviour ``name``), or a
:class:`~mlagents_modelreg.host.behaviors.MultiBehaviorEnv` that names its behaviours. The host
knows no environment by name: the launcher says which factory serves it (the launchers that
``make_launcher`` writes all name :func:`mlagents_modelreg.launchers.factory.make_from_spec`,
which reads the env spec beside the launcher).

``num_areas`` follows Unity: a build holds ``areas_per_build`` agent areas (the host's
``--areas-per-build``, default 1), and the trainer's ``--num-areas N`` asks for N copies of
them, so the factory gets ``areas_per_build * max(1, N)``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from mlagents_modelreg.host.errors import HostError

EnvFactory = Callable[..., object]
"""``factory(name, *, num_areas, seed)`` -> a VectorEnv or a MultiBehaviorEnv."""


def import_factory(path: str | None) -> EnvFactory:
    """Imports a ``"package.module:function"`` factory.

    Args:
        path: The factory's import path (the ``--factory`` argument; None when it is missing).

    Returns:
        The callable.

    Raises:
        HostError: The path is missing or malformed, cannot be imported, or is not callable.
    """
    if not path:
        raise HostError(
            "--factory: expected the 'package.module:function' that builds the env, got none "
            "(a launcher written by `python -m mlagents_modelreg.launchers.make_launcher` "
            "passes it)"
        )
    module_name, _, attribute = path.partition(":")
    if not module_name or not attribute:
        raise HostError(f"--factory: expected 'package.module:function', got {path!r}")
    try:
        target: object = importlib.import_module(module_name)
        for part in attribute.split("."):
            target = getattr(target, part)
    except (ImportError, AttributeError) as error:
        raise HostError(f"--factory: {path!r} cannot be imported: {error}") from error
    if not callable(target):
        raise HostError(f"--factory: expected a callable, got a {type(target).__name__} ({path!r})")
    return target


def make_env(
    path: str | None, name: str, *, num_areas: int, seed: int | None, areas_per_build: int = 1
) -> object:
    """Imports a factory and builds the env it serves under a launcher name.

    Args:
        path: The factory's import path (None when ``--factory`` is missing).
        name: Launcher (behaviour) name.
        num_areas: The trainer's num_areas (rl_initialization_input; 0 means 1).
        seed: The trainer's seed (the host also passes it to the first reset).
        areas_per_build: Agent areas of one build.

    Returns:
        The env, built with ``areas_per_build * max(1, num_areas)`` areas.

    Raises:
        HostError: The factory is missing or cannot be imported, or areas_per_build is below 1.
    """
    if areas_per_build < 1:
        raise HostError(
            f"behaviour {name!r}: --areas-per-build: expected an integer >= 1, "
            f"got {areas_per_build!r}"
        )
    try:
        factory = import_factory(path)
    except HostError as error:
        raise HostError(f"behaviour {name!r}: {error}") from error.__cause__
    return factory(name, num_areas=areas_per_build * max(1, num_areas), seed=seed)
