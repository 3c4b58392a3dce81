"""The trainer's gRPC server listens on localhost only.

ML-Agents' RpcCommunicator.create_server listens on `[::]` (every interface, so that a build
in another container can connect): anyone who can reach the machine could connect and feed
the trainer observations. Builds started by `--env` and the Unity Editor run on the same
machine and connect to localhost, so the server is bound to localhost. Set
MLAGENTS_MODELREG_GRPC_HOST (for instance to `[::]`) where the build runs elsewhere.

The communicator is created in ML-Agents' environment workers, which are forked from
mlagents-learn after the plugins load, so they inherit the replaced method.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import grpc
from mlagents_envs.communicator_objects.unity_to_external_pb2_grpc import (
    add_UnityToExternalProtoServicer_to_server,
)
from mlagents_envs.exception import UnityWorkerInUseException
from mlagents_envs.rpc_communicator import RpcCommunicator, UnityToExternalServicerImplementation

HOST_VARIABLE = "MLAGENTS_MODELREG_GRPC_HOST"
DEFAULT_HOST = "localhost"


def listen_address(port: int) -> str:
    """Where the server listens: localhost unless MLAGENTS_MODELREG_GRPC_HOST says otherwise."""
    return f"{os.environ.get(HOST_VARIABLE) or DEFAULT_HOST}:{port}"


def _create_server(self: RpcCommunicator) -> None:
    """RpcCommunicator.create_server of ML-Agents 1.1.0, on listen_address()."""
    self.check_port(self.port)
    try:
        self.server = grpc.server(
            thread_pool=ThreadPoolExecutor(max_workers=10),
            options=(("grpc.so_reuseport", 1),),
        )
        self.unity_to_external = UnityToExternalServicerImplementation()
        add_UnityToExternalProtoServicer_to_server(self.unity_to_external, self.server)
        self.server.add_insecure_port(listen_address(self.port))
        self.server.start()
        self.is_open = True
    except Exception as error:
        raise UnityWorkerInUseException(self.worker_id) from error


def install() -> None:
    """Replaces RpcCommunicator.create_server in this process (and its later forks)."""
    RpcCommunicator.create_server = _create_server  # type: ignore[method-assign]
