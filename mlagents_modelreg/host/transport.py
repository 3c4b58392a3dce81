"""The gRPC client side of ``UnityToExternalProto.Exchange``, carrying raw bytes."""

from __future__ import annotations

from typing import Protocol

import grpc

from mlagents_modelreg.host.errors import HostError

EXCHANGE_METHOD = "/communicator_objects.UnityToExternalProto/Exchange"


class Exchanger(Protocol):
    """What the host loop needs of a connection (TrainerConnection, or a stand-in)."""

    def exchange(self, payload: bytes, *, timeout_s: float | None = None) -> bytes:
        """Sends one serialized UnityMessageProto and returns the serialized reply."""
        ...


class TrainerGoneError(Exception):
    """The trainer's server went away (closed, crashed or never answered in time).

    Attributes:
        timed_out: The trainer missed the deadline rather than closing the connection.
    """

    def __init__(self, message: str, *, timed_out: bool) -> None:
        """Records the cause.

        Args:
            message: The gRPC status and details.
            timed_out: Whether the deadline passed.
        """
        super().__init__(message)
        self.timed_out = timed_out


class TrainerConnection:
    """One channel to mlagents' server; every call is one Exchange."""

    def __init__(self, port: int, timeout_s: float) -> None:
        """Opens the channel (lazily: nothing is sent yet).

        Args:
            port: The port the trainer listens on (``--mlagents-port``).
            timeout_s: Deadline of the first Exchange (the wait for the trainer to answer at
                all); later ones have none unless given one.
        """
        self._timeout_s = timeout_s
        self._channel = grpc.insecure_channel(
            f"localhost:{port}",
            options=[
                ("grpc.max_send_message_length", -1),
                ("grpc.max_receive_message_length", -1),
                # A proxy configured for the user's shell must not capture localhost.
                ("grpc.enable_http_proxy", 0),
            ],
        )
        self._exchange = self._channel.unary_unary(EXCHANGE_METHOD)
        self._connected = False

    def exchange(self, payload: bytes, *, timeout_s: float | None = None) -> bytes:
        """Sends one UnityMessageProto and returns the trainer's reply.

        Args:
            payload: Serialized UnityMessageProto.
            timeout_s: Deadline for this call; by default the first call's is the
                connection's timeout and later calls have none.

        Returns:
            The serialized reply.

        Raises:
            TrainerGoneError: The server is unreachable, cancelled the call or missed the deadline.
            HostError: The server rejected the message (for instance, too large).
        """
        timeout = timeout_s
        if timeout is None and not self._connected:
            timeout = self._timeout_s
        try:
            # Until the first reply the server may still be starting: wait for it. Once it
            # has answered, wait as a Unity build does, without a deadline: a trainer may be
            # busy for minutes between two steps (a burst of updates, saving a large replay
            # buffer); if it dies, its connection closes and the call fails at once.
            reply = self._exchange(payload, timeout=timeout, wait_for_ready=not self._connected)
        except grpc.RpcError as error:
            code = error.code() if isinstance(error, grpc.Call) else None
            details = error.details() if isinstance(error, grpc.Call) else str(error)
            if code is not None and code in (
                grpc.StatusCode.UNAVAILABLE,
                grpc.StatusCode.CANCELLED,
                grpc.StatusCode.DEADLINE_EXCEEDED,
            ):
                timed_out = code == grpc.StatusCode.DEADLINE_EXCEEDED
                raise TrainerGoneError(f"{code.name}: {details}", timed_out=timed_out) from error
            if code == grpc.StatusCode.RESOURCE_EXHAUSTED:
                raise HostError(
                    f"the trainer refused a {len(payload)}-byte message ({details}); its gRPC "
                    "server accepts at most 4 MiB: use fewer agents or smaller observations"
                ) from error
            raise HostError(f"Exchange failed: {code}: {details}") from error
        self._connected = True
        return reply

    def close(self) -> None:
        """Closes the channel."""
        self._channel.close()
