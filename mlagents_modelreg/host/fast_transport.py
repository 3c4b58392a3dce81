"""The switch for the fast observation transport, on both ends of the connection.

On the trainer's end it replaces ML-Agents' request parser and its in-process Pipe
(mlagents_modelreg.runtime.grpc_bind) and the busy wait for environment workers
(mlagents_modelreg.runtime.env_manager); on the build's end (mlagents_modelreg.host) uint8 images
go as PNGs. MLAGENTS_MODELREG_FAST_TRANSPORT=0 turns all of it off: ML-Agents' own code and float
images, for comparisons and bug reports. The host inherits the variable from mlagents-learn.
"""

from __future__ import annotations

import os

FAST_TRANSPORT_VARIABLE = "MLAGENTS_MODELREG_FAST_TRANSPORT"


def fast_transport_enabled() -> bool:
    """False where MLAGENTS_MODELREG_FAST_TRANSPORT is 0."""
    return os.environ.get(FAST_TRANSPORT_VARIABLE, "1") != "0"
