"""Old home of the spec launchers' factory, kept for launchers written by an older version.

Such a launcher runs ``python -m mlagents_modelreg.host NAME --factory
mlagents_modelreg.envs.gym_factory:make_from_spec``. :func:`make_from_spec` still serves its
spec, and warns once (FutureWarning, and in the host's log) that the launcher should be
rewritten: ``python -m mlagents_modelreg.launchers.make_launcher --rewrite NAME --dir FOLDER``.
Nothing else of the old module is kept; the spec and the factory live in
:mod:`mlagents_modelreg.launchers`.
"""

from __future__ import annotations

import logging
import warnings

from mlagents_modelreg.launchers import factory

_warned = False


def make_from_spec(name: str, *, num_areas: int, seed: int | None) -> factory.BuiltEnv:
    """:func:`mlagents_modelreg.launchers.factory.make_from_spec`, warning on the first call.

    Args:
        name: Launcher (behaviour) name.
        num_areas: The trainer's num_areas.
        seed: The trainer's seed.

    Returns:
        The env.

    Raises:
        HostError: As the new factory raises it.
    """
    global _warned
    if not _warned:
        _warned = True
        message = (
            f"behaviour {name!r}: the launcher runs the factory "
            "mlagents_modelreg.envs.gym_factory:make_from_spec, which moved to "
            "mlagents_modelreg.launchers.factory:make_from_spec; rewrite the launcher with "
            f"`python -m mlagents_modelreg.launchers.make_launcher --rewrite {name} --dir FOLDER`"
        )
        warnings.warn(message, FutureWarning, stacklevel=2)
        logging.getLogger("mlagents_modelreg.host").warning("%s", message)
    return factory.make_from_spec(name, num_areas=num_areas, seed=seed)


__all__ = ["make_from_spec"]
