"""Serves gymnasium vector environments to mlagents-learn as if they were Unity builds.

``mlagents-learn CONFIG --env=envs/3DBall`` starts the launcher ``envs/3DBall``, which runs
``python -m mlagents_modelreg.host 3DBall ...``: the host connects to the trainer's gRPC server
and speaks the Unity side of the protocol (see :mod:`mlagents_modelreg.host.serve`).
"""

from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.registry import make_env, register_env
from mlagents_modelreg.host.serve import serve

__all__ = ["HostError", "make_env", "register_env", "serve"]
