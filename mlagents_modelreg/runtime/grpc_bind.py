"""The trainer's gRPC server: on localhost only, and without protobuf's slow paths.

ML-Agents' RpcCommunicator.create_server listens on `[::]` (every interface, so that a build
in another container can connect): anyone who can reach the machine could connect and feed
the trainer observations. Builds started by `--env` and the Unity Editor run on the same
machine and connect to localhost, so the server is bound to localhost. Set
MLAGENTS_MODELREG_GRPC_HOST (for instance to `[::]`) where the build runs elsewhere.

Two parts of ML-Agents' server cost more than the environment step itself on Python 3.11,
where protobuf 3.20 has no compiled backend, and are replaced behind the same interface:
- the request deserializer: ``UnityMessageProto.FromString`` decodes float observations one
  element at a time; :func:`mlagents_modelreg.runtime.message_parsing.parse_unity_message` gives the
  same message some 80 times faster for a CartPolePixels frame;
- the hand-over between the gRPC thread and the environment worker's main thread:
  ML-Agents' servicer uses a multiprocessing Pipe inside one process, which pickles, that is
  serializes and parses again, every message in both directions. :class:`ThreadChannel`
  hands the objects over with a queue.
MLAGENTS_MODELREG_FAST_TRANSPORT=0 keeps ML-Agents' own (mlagents_modelreg.host.fast_transport):
its servicer with its Pipe, registered by its own add_UnityToExternalProtoServicer_to_server;
only the address stays localhost.

The replacement keeps ML-Agents' seams: the servicer class and the registration function are
looked up in mlagents_envs.rpc_communicator when the server is created, as ML-Agents' own
create_server does, so that code (and ML-Agents' tests) that replaces them there is obeyed;
the fast servicer is used only while the class there is still ML-Agents' own.

The communicator is created in ML-Agents' environment workers, which are forked from
mlagents-learn after the plugins load, so they inherit the replaced method.
"""

from __future__ import annotations

import os
import queue
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import grpc
from mlagents_envs import rpc_communicator
from mlagents_envs.communicator_objects.unity_message_pb2 import UnityMessageProto
from mlagents_envs.exception import UnityWorkerInUseException
from mlagents_envs.logging_util import get_logger
from mlagents_envs.rpc_communicator import RpcCommunicator, UnityToExternalServicerImplementation

from mlagents_modelreg.host.fast_transport import fast_transport_enabled
from mlagents_modelreg.runtime.message_parsing import fast_parsing_available, parse_unity_message

SERVICE_NAME = "communicator_objects.UnityToExternalProto"

logger = get_logger(__name__)

HOST_VARIABLE = "MLAGENTS_MODELREG_GRPC_HOST"
DEFAULT_HOST = "localhost"


def listen_address(port: int) -> str:
    """Where the server listens: localhost unless MLAGENTS_MODELREG_GRPC_HOST says otherwise."""
    return f"{os.environ.get(HOST_VARIABLE) or DEFAULT_HOST}:{port}"


_CLOSED = object()


class ThreadChannel:
    """One end of a two-way channel between threads of one process.

    Has the methods of multiprocessing's Connection that RpcCommunicator and its servicer
    use (send, recv, poll, close) but passes the objects themselves, not pickled copies. As
    with a Pipe, once one end is closed the other end's recv raises EOFError (so a gRPC thread
    waiting for an answer is released when the communicator closes).
    """

    def __init__(self, inbox: queue.SimpleQueue[Any], outbox: queue.SimpleQueue[Any]) -> None:
        """Creates the end that reads inbox and writes outbox (see :meth:`pair`)."""
        self._inbox = inbox
        self._outbox = outbox
        self._waiting: list[Any] = []

    @classmethod
    def pair(cls) -> tuple[ThreadChannel, ThreadChannel]:
        """Two connected ends."""
        left: queue.SimpleQueue[Any] = queue.SimpleQueue()
        right: queue.SimpleQueue[Any] = queue.SimpleQueue()
        return cls(left, right), cls(right, left)

    def send(self, obj: Any) -> None:
        """Hands obj to the other end."""
        self._outbox.put(obj)

    def recv(self) -> Any:
        """The next object the other end sent, waiting for it.

        Raises:
            EOFError: The other end is closed and nothing is left to read.
        """
        obj = self._waiting.pop() if self._waiting else self._inbox.get()
        if obj is _CLOSED:
            self._waiting.append(obj)
            raise EOFError("the other end of the channel is closed")
        return obj

    def poll(self, timeout: float | None = 0.0) -> bool:
        """Whether recv returns at once, after waiting up to timeout seconds (None: forever)."""
        if self._waiting:
            return True
        try:
            self._waiting.append(self._inbox.get(timeout=timeout))
        except queue.Empty:
            return False
        return True

    def close(self) -> None:
        """Tells the other end that nothing more will come."""
        self._outbox.put(_CLOSED)


class ThreadChannelServicer(UnityToExternalServicerImplementation):
    """ML-Agents' servicer with a ThreadChannel instead of a multiprocessing Pipe.

    It serves one environment: the first connection (gRPC peer) that sends a message is this
    worker's environment, and any other is refused (PERMISSION_DENIED) and logged once, so
    that a second process on the machine cannot feed this worker transitions. ML-Agents' own
    servicer takes every connection's messages as the environment's.
    """

    def __init__(self) -> None:
        self.parent_conn, self.child_conn = ThreadChannel.pair()
        self._environment_peer: str | None = None
        self._refused: set[str] = set()
        self._peer_lock = threading.Lock()

    def _admits(self, peer: str) -> bool:
        """Whether `peer` is this worker's environment (the first peer to send a message)."""
        with self._peer_lock:
            if self._environment_peer is None:
                self._environment_peer = peer
            if peer == self._environment_peer:
                return True
            first_refusal = peer not in self._refused
            self._refused.add(peer)
        if first_refusal:
            logger.warning(
                f"refused a second environment connection from {peer}: this worker's"
                f" environment is connected from {self._environment_peer} (one per worker)"
            )
        return False

    def Exchange(self, request: UnityMessageProto, context: grpc.ServicerContext) -> Any:  # noqa: N802 - gRPC's method name
        """ML-Agents' Exchange, for this worker's environment only."""
        if not self._admits(context.peer()):
            context.abort(
                grpc.StatusCode.PERMISSION_DENIED,
                "this trainer worker serves one environment, and another is connected",
            )
        return super().Exchange(request, context)


def _add_servicer(
    servicer: UnityToExternalServicerImplementation,
    server: grpc.Server,
    deserialize: Callable[[bytes], UnityMessageProto],
) -> None:
    """add_UnityToExternalProtoServicer_to_server, with a chosen request deserializer."""
    handlers = {
        "Exchange": grpc.unary_unary_rpc_method_handler(
            servicer.Exchange,
            request_deserializer=deserialize,
            response_serializer=UnityMessageProto.SerializeToString,
        )
    }
    server.add_generic_rpc_handlers((grpc.method_handlers_generic_handler(SERVICE_NAME, handlers),))


def _create_server(self: RpcCommunicator) -> None:
    """RpcCommunicator.create_server of ML-Agents 1.1.0, on listen_address(), fast."""
    self.check_port(self.port)
    try:
        self.server = grpc.server(
            thread_pool=ThreadPoolExecutor(max_workers=10),
            options=(("grpc.so_reuseport", 1),),
        )
        servicer_class = rpc_communicator.UnityToExternalServicerImplementation
        if fast_transport_enabled() and servicer_class is UnityToExternalServicerImplementation:
            self.unity_to_external = ThreadChannelServicer()
            fast = fast_parsing_available()
            deserialize = parse_unity_message if fast else UnityMessageProto.FromString
            _add_servicer(self.unity_to_external, self.server, deserialize)
        else:  # ML-Agents' own servicer and registration, or whatever replaced them there
            self.unity_to_external = servicer_class()
            rpc_communicator.add_UnityToExternalProtoServicer_to_server(
                self.unity_to_external, self.server
            )
        self.server.add_insecure_port(listen_address(self.port))
        self.server.start()
        self.is_open = True
    except Exception as error:
        raise UnityWorkerInUseException(self.worker_id) from error


def install() -> None:
    """Replaces RpcCommunicator.create_server in this process (and its later forks)."""
    RpcCommunicator.create_server = _create_server  # type: ignore[method-assign]
