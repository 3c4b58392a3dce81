"""Serves gymnasium vector environments to mlagents-learn as if they were Unity builds.

``mlagents-learn CONFIG --env=envs/NAME`` starts the launcher ``envs/NAME``, which runs
``python -m mlagents_modelreg.host NAME --factory ...``: the host builds the env with that
factory (see :mod:`mlagents_modelreg.host.env_factory`), connects to the trainer's gRPC server
and speaks the Unity side of the protocol (see :mod:`mlagents_modelreg.host.serve`). It knows
no environment by name.
"""

from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.serve import serve

__all__ = ["HostError", "serve"]
