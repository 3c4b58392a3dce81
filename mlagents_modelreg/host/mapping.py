"""How the host maps an env onto behaviours: the one mapping the host and ``describe`` use.

A :class:`~mlagents_modelreg.host.behaviors.MultiBehaviorEnv` names its behaviours; a NEXT_STEP
gymnasium VectorEnv is one behaviour, named after the launcher, one agent per slot
(:class:`~mlagents_modelreg.host.vector_behavior.VectorEnvBehavior`). Each behaviour's spaces
become a :class:`~mlagents_modelreg.host.spaces.BehaviorAdapter`, which the host uses to talk
to ML-Agents about it.
"""

from __future__ import annotations

from typing import NamedTuple

from mlagents_modelreg.host.behaviors import MultiBehaviorEnv
from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.spaces import BehaviorAdapter
from mlagents_modelreg.host.vector_behavior import as_multi_behavior


class ServedEnv(NamedTuple):
    """An env as the host serves it.

    Attributes:
        env: The env as a MultiBehaviorEnv.
        adapters: One adapter per behaviour, in the order the trainer is told about them.
    """

    env: MultiBehaviorEnv
    adapters: tuple[BehaviorAdapter, ...]


def serve_as_behaviors(launcher: str, env: object, *, png_images: bool = False) -> ServedEnv:
    """Maps the env a factory returned onto the behaviours the trainer sees.

    Args:
        launcher: The launcher's name, the behaviour name of a VectorEnv.
        env: A MultiBehaviorEnv, or a NEXT_STEP gymnasium VectorEnv.
        png_images: Send uint8 images as PNGs (the trainer must read them).

    Returns:
        The env and its behaviours' adapters.

    Raises:
        HostError: The host cannot serve the env: it is of another type, its behaviour names
            are missing or repeated, or a space is unsupported. The env is closed first.
    """
    try:
        served = as_multi_behavior(launcher, env)
        names = [b.name for b in served.behaviors]
        if not names or len(set(names)) != len(names):
            raise HostError(
                f"behaviour {launcher!r}: behaviors: expected one or more distinct behaviour "
                f"names, got {names}"
            )
        adapters = tuple(
            BehaviorAdapter.from_spaces(b, png_images=png_images) for b in served.behaviors
        )
    except HostError:
        close = getattr(env, "close", None)
        if callable(close):
            close()
        raise
    return ServedEnv(served, adapters)
