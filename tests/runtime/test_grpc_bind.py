"""The trainer's gRPC server: localhost, the thread channel and the fast request parser."""

from __future__ import annotations

import threading
import time
from unittest import mock

import grpc
import pytest
from mlagents_envs import rpc_communicator
from mlagents_envs.communicator_objects.unity_input_pb2 import UnityInputProto
from mlagents_envs.communicator_objects.unity_message_pb2 import UnityMessageProto
from mlagents_envs.exception import UnityEnvironmentException, UnityTimeOutException
from mlagents_envs.rpc_communicator import RpcCommunicator, UnityToExternalServicerImplementation
from mlagents_learn_helpers import free_port

from mlagents_modelreg.host.fast_transport import FAST_TRANSPORT_VARIABLE
from mlagents_modelreg.host.wire import length_delimited
from mlagents_modelreg.runtime import grpc_bind
from mlagents_modelreg.runtime.grpc_bind import ThreadChannel, ThreadChannelServicer


def test_thread_channel_passes_the_objects_themselves_both_ways() -> None:
    left, right = ThreadChannel.pair()
    message = UnityMessageProto()
    left.send(message)
    assert right.poll(1.0)
    assert right.recv() is message
    right.send("answer")
    assert left.recv() == "answer"


def test_thread_channel_poll_waits_at_most_its_timeout() -> None:
    left, right = ThreadChannel.pair()
    start = time.monotonic()
    assert not right.poll(0.2)
    assert 0.15 < time.monotonic() - start < 2.0
    threading.Timer(0.1, left.send, args=("late",)).start()
    assert right.poll(5.0)
    assert right.recv() == "late"


def test_closing_one_end_releases_a_reader_of_the_other_with_eof() -> None:
    left, right = ThreadChannel.pair()
    errors: list[BaseException] = []

    def read() -> None:
        try:
            right.recv()
        except EOFError as error:
            errors.append(error)

    reader = threading.Thread(target=read)
    reader.start()
    left.close()
    reader.join(5.0)
    assert not reader.is_alive()
    assert len(errors) == 1
    assert right.poll() and right.poll()  # stays readable (as EOF), like a closed Pipe
    with pytest.raises(EOFError):
        right.recv()


@pytest.mark.parametrize("fast", ["1", "0"])
def test_a_build_message_reaches_the_communicator_parsed(
    fast: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(FAST_TRANSPORT_VARIABLE, fast)
    monkeypatch.setattr(RpcCommunicator, "create_server", grpc_bind._create_server)
    port = free_port()
    communicator = RpcCommunicator(worker_id=0, base_port=port)
    servicer = communicator.unity_to_external
    expected_class = ThreadChannelServicer if fast == "1" else UnityToExternalServicerImplementation
    assert type(servicer) is expected_class

    floats = length_delimited(4, length_delimited(1, b"\x00\x00\x80?\x00\x00\x00\xc0"))
    observation = length_delimited(13, length_delimited(1, b"\x02") + floats)
    entry = length_delimited(1, b"B?team=0") + length_delimited(2, length_delimited(1, observation))
    request = length_delimited(1, b"\x08\xc8\x01") + length_delimited(
        2, length_delimited(1, length_delimited(2, entry))
    )
    replies: list[bytes] = []
    channel = grpc.insecure_channel(f"localhost:{port}")
    exchange = channel.unary_unary(f"/{grpc_bind.SERVICE_NAME}/Exchange")
    client = threading.Thread(target=lambda: replies.append(exchange(request, timeout=20)))
    client.start()
    try:
        assert servicer.parent_conn.poll(20)
        received = servicer.parent_conn.recv()
        assert received == UnityMessageProto.FromString(request)
        answer = UnityMessageProto()
        answer.header.status = 200
        servicer.parent_conn.send(answer)
        client.join(20)
        assert replies == [answer.SerializeToString()]
    finally:
        channel.close()
        communicator.close()


def test_the_server_listens_on_localhost_unless_told_otherwise(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.delenv(grpc_bind.HOST_VARIABLE, raising=False)
    assert grpc_bind.listen_address(5005) == "localhost:5005"
    monkeypatch.setenv(grpc_bind.HOST_VARIABLE, "[::]")
    assert grpc_bind.listen_address(5005) == "[::]:5005"


@pytest.fixture
def ours(monkeypatch: pytest.MonkeyPatch) -> None:
    """RpcCommunicator.create_server replaced by this package's, as the plugin does."""
    monkeypatch.setattr(RpcCommunicator, "create_server", grpc_bind._create_server)


@pytest.mark.parametrize("fast", ["1", "0"])
@pytest.mark.parametrize(
    ("polled", "callback", "expected"),
    [
        (True, None, None),
        (None, None, UnityTimeOutException),
        (None, "raises", UnityEnvironmentException),
    ],
    ids=["initialize-ok", "initialize-timeout", "initialize-callback"],
)
def test_mlagents_initialize_tests_replace_the_servicer_where_mlagents_looks_it_up(
    ours: None,
    fast: str,
    polled: bool | None,
    callback: str | None,
    expected: type[Exception] | None,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """ML-Agents' own test_rpc_communicator initialize tests, with our create_server."""
    monkeypatch.setenv(FAST_TRANSPORT_VARIABLE, fast)

    def poll_callback() -> None:
        raise UnityEnvironmentException("from the callback")

    with (
        mock.patch("grpc.server"),
        mock.patch("mlagents_envs.rpc_communicator.UnityToExternalServicerImplementation"),
    ):
        communicator = RpcCommunicator(base_port=free_port(), timeout_wait=0.25)
        assert isinstance(communicator.unity_to_external, mock.Mock)  # the replaced class's
        communicator.unity_to_external.parent_conn.poll.return_value = polled
        if expected is None:
            communicator.initialize(UnityInputProto())
        else:
            with pytest.raises(expected):
                communicator.initialize(
                    UnityInputProto(), poll_callback=poll_callback if callback else None
                )
        communicator.unity_to_external.parent_conn.poll.assert_called()


@pytest.mark.parametrize("fast", ["1", "0"])
def test_fast_transport_off_registers_mlagents_own_servicer_with_its_own_function(
    ours: None, fast: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(FAST_TRANSPORT_VARIABLE, fast)
    registered: list[object] = []
    real = rpc_communicator.add_UnityToExternalProtoServicer_to_server

    def add(servicer: object, server: grpc.Server) -> None:
        registered.append(servicer)
        real(servicer, server)

    monkeypatch.setattr(rpc_communicator, "add_UnityToExternalProtoServicer_to_server", add)
    communicator = RpcCommunicator(base_port=free_port())
    try:
        servicer = communicator.unity_to_external
        if fast == "0":
            assert type(servicer) is UnityToExternalServicerImplementation
            assert registered == [servicer]
        else:
            assert type(servicer) is ThreadChannelServicer
            assert registered == []
    finally:
        communicator.close()


def test_a_second_environment_connection_is_refused_and_logged(
    ours: None, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    monkeypatch.setenv(FAST_TRANSPORT_VARIABLE, "1")
    port = free_port()
    communicator = RpcCommunicator(worker_id=0, base_port=port)
    servicer = communicator.unity_to_external
    request = UnityMessageProto()
    request.header.status = 200
    answer = UnityMessageProto()
    answer.header.status = 200

    def answer_each(count: int) -> None:
        for _ in range(count):
            assert servicer.parent_conn.poll(20)
            servicer.parent_conn.recv()
            servicer.parent_conn.send(answer)

    # Two connections, as from two processes (channels of one process share one otherwise).
    separate = [("grpc.use_local_subchannel_pool", 1)]
    channels = [grpc.insecure_channel(f"localhost:{port}", options=separate) for _ in range(2)]
    environment, intruder = (
        channel.unary_unary(
            f"/{grpc_bind.SERVICE_NAME}/Exchange",
            request_serializer=UnityMessageProto.SerializeToString,
            response_deserializer=UnityMessageProto.FromString,
        )
        for channel in channels
    )
    trainer = threading.Thread(target=answer_each, args=(2,))
    trainer.start()
    try:
        assert environment(request, timeout=20) == answer
        with pytest.raises(grpc.RpcError) as refused:
            intruder(request, timeout=20)
        assert refused.value.code() == grpc.StatusCode.PERMISSION_DENIED
        assert "serves one environment" in str(refused.value.details())
        assert environment(request, timeout=20) == answer  # the environment goes on
        trainer.join(20)
    finally:
        for channel in channels:
            channel.close()
        communicator.close()
    assert any("refused a second environment connection" in r.message for r in caplog.records)
