"""A fast, exact parser for the step messages a build sends to mlagents-learn.

ML-Agents 1.1.0 pins protobuf < 3.21, which on Python 3.11 has only its pure-Python backend.
That backend decodes a packed ``repeated float`` one element at a time: the 10,800 floats of a
CartPolePixels frame difference take about 27 ms to parse, and a 9x84x84 frame stack about
360 ms, on every step. This parser takes the float observations out of the wire bytes with
numpy, parses the small rest with the generated class, and puts the values back into the
parsed message, so ML-Agents reads the same ``UnityMessageProto`` it would have got from
``UnityMessageProto.FromString``.

It relies on one internal of protobuf's pure-Python containers (the ``_values`` list of
RepeatedScalarFieldContainer): :func:`fast_parsing_available` checks it is there and that a
sample message parses to the same message both ways, and :func:`parse_unity_message` falls
back to ``FromString`` for anything it does not recognise (a field repeated where it merges,
duplicate map keys, unpacked floats, malformed bytes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from google.protobuf.internal import api_implementation
from mlagents_envs.communicator_objects.unity_message_pb2 import UnityMessageProto

from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.wire import LENGTH_DELIMITED, encode_varint, iter_fields, tag

# Field numbers on the path UnityMessageProto -> ... -> ObservationProto.float_data.data.
_UNITY_OUTPUT = 2  # UnityMessageProto.unity_output
_RL_OUTPUT = 1  # UnityOutputProto.rl_output
_AGENT_INFOS = 2  # UnityRLOutputProto.agentInfos (map<string, ListAgentInfoProto>)
_MAP_KEY, _MAP_VALUE = 1, 2
_AGENT_INFO = 1  # ListAgentInfoProto.value
_OBSERVATIONS = 13  # AgentInfoProto.observations
_COMPRESSED_DATA, _FLOAT_DATA = 3, 4  # ObservationProto's oneof observation_data
_FLOAT_VALUES = 1  # ObservationProto.FloatData.data (packed)

_EMPTY_FLOAT_DATA = tag(_FLOAT_DATA, LENGTH_DELIMITED) + encode_varint(0)


class _FallBackError(Exception):
    """The message holds something the fast path does not reproduce exactly."""


@dataclass(frozen=True)
class _FloatObservation:
    behavior_key: str
    agent_index: int
    observation_index: int
    values: np.ndarray


def _wrap(field_number: int, payload: bytes) -> bytes:
    return tag(field_number, LENGTH_DELIMITED) + encode_varint(len(payload)) + payload


class _Stripper:
    """Copies a UnityMessageProto with every float observation emptied, keeping the values."""

    def __init__(self, data: bytes) -> None:
        self.data = data
        self.found: list[_FloatObservation] = []
        self._keys: set[str] = set()

    def message(self) -> bytes:
        return self._copy(0, len(self.data), _UNITY_OUTPUT, self._unity_output)

    def _copy(self, start: int, end: int, path_field: int, descend) -> bytes:
        """Copies fields verbatim except ``path_field``, which ``descend`` rewrites (once)."""
        data = self.data
        parts: list[bytes] = []
        copied_from = start
        seen = False
        for number, wire_type, a, b in _fields(data, start, end):
            if number != path_field or wire_type != LENGTH_DELIMITED:
                continue
            if seen:  # a second occurrence merges into the first: leave that to protobuf
                raise _FallBackError
            seen = True
            field_start = _field_start(data, number, a, b)
            parts.append(data[copied_from:field_start])
            parts.append(_wrap(path_field, descend(a, b)))
            copied_from = b
        parts.append(data[copied_from:end])
        return b"".join(parts)

    def _unity_output(self, start: int, end: int) -> bytes:
        return self._copy(start, end, _RL_OUTPUT, self._rl_output)

    def _rl_output(self, start: int, end: int) -> bytes:
        data = self.data
        parts: list[bytes] = []
        copied_from = start
        for number, wire_type, a, b in _fields(data, start, end):
            if number != _AGENT_INFOS or wire_type != LENGTH_DELIMITED:
                continue
            field_start = _field_start(data, number, a, b)
            parts.append(data[copied_from:field_start])
            parts.append(_wrap(_AGENT_INFOS, self._map_entry(a, b)))
            copied_from = b
        parts.append(data[copied_from:end])
        return b"".join(parts)

    def _map_entry(self, start: int, end: int) -> bytes:
        data = self.data
        key: str | None = None
        value: tuple[int, int] | None = None
        for number, wire_type, a, b in _fields(data, start, end):
            if wire_type != LENGTH_DELIMITED or number not in (_MAP_KEY, _MAP_VALUE):
                raise _FallBackError
            if number == _MAP_KEY:
                key = data[a:b].decode("utf-8")
            elif value is None:
                value = (a, b)
            else:
                raise _FallBackError
        if key is None or key in self._keys:
            raise _FallBackError
        self._keys.add(key)
        if value is None:
            return data[start:end]
        agents = self._agent_list(key, *value)
        return _wrap(_MAP_KEY, key.encode("utf-8")) + _wrap(_MAP_VALUE, agents)

    def _agent_list(self, key: str, start: int, end: int) -> bytes:
        data = self.data
        parts: list[bytes] = []
        copied_from = start
        for agent_index, (number, wire_type, a, b) in enumerate(_fields(data, start, end)):
            if number != _AGENT_INFO or wire_type != LENGTH_DELIMITED:
                raise _FallBackError
            parts.append(data[copied_from : _field_start(data, number, a, b)])
            parts.append(_wrap(_AGENT_INFO, self._agent(key, agent_index, a, b)))
            copied_from = b
        parts.append(data[copied_from:end])
        return b"".join(parts)

    def _agent(self, key: str, agent_index: int, start: int, end: int) -> bytes:
        data = self.data
        parts: list[bytes] = []
        copied_from = start
        observation_index = 0
        for number, wire_type, a, b in _fields(data, start, end):
            if number != _OBSERVATIONS:
                continue
            if wire_type != LENGTH_DELIMITED:
                raise _FallBackError
            parts.append(data[copied_from : _field_start(data, number, a, b)])
            stripped = self._observation(key, agent_index, observation_index, a, b)
            parts.append(_wrap(_OBSERVATIONS, stripped))
            copied_from = b
            observation_index += 1
        parts.append(data[copied_from:end])
        return b"".join(parts)

    def _observation(
        self, key: str, agent_index: int, observation_index: int, start: int, end: int
    ) -> bytes:
        data = self.data
        float_data: tuple[int, int, int] | None = None
        for number, wire_type, a, b in _fields(data, start, end):
            if number not in (_COMPRESSED_DATA, _FLOAT_DATA):
                continue
            if number == _COMPRESSED_DATA or float_data is not None:
                raise _FallBackError  # oneof switching or merging: protobuf's rules apply
            if wire_type != LENGTH_DELIMITED:
                raise _FallBackError
            float_data = (_field_start(data, number, a, b), a, b)
        if float_data is None:
            return data[start:end]
        field_start, a, b = float_data
        values = self._packed_floats(a, b)
        self.found.append(_FloatObservation(key, agent_index, observation_index, values))
        return data[start:field_start] + _EMPTY_FLOAT_DATA + data[b:end]

    def _packed_floats(self, start: int, end: int) -> np.ndarray:
        chunks: list[np.ndarray] = []
        for number, wire_type, a, b in _fields(self.data, start, end):
            if number != _FLOAT_VALUES or wire_type != LENGTH_DELIMITED or (b - a) % 4:
                raise _FallBackError
            chunks.append(np.frombuffer(self.data, dtype="<f4", count=(b - a) // 4, offset=a))
        if len(chunks) == 1:
            return chunks[0]
        return np.concatenate(chunks) if chunks else np.zeros(0, dtype="<f4")


def _fields(data: bytes, start: int, end: int):
    try:
        yield from iter_fields(data, start, end)
    except HostError as error:
        raise _FallBackError from error


def _field_start(data: bytes, number: int, payload_start: int, payload_end: int) -> int:
    """Offset of the key of the length-delimited field whose payload is data[start:end].

    Protobuf writes keys and lengths as minimal varints; a field written otherwise is left
    to protobuf.
    """
    head = tag(number, LENGTH_DELIMITED) + encode_varint(payload_end - payload_start)
    field_start = payload_start - len(head)
    if field_start < 0 or data[field_start:payload_start] != head:
        raise _FallBackError
    return field_start


def _fill(message: UnityMessageProto, found: list[_FloatObservation]) -> None:
    agent_infos = message.unity_output.rl_output.agentInfos
    for item in found:
        observation = (
            agent_infos[item.behavior_key]
            .value[item.agent_index]
            .observations[item.observation_index]
        )
        container = observation.float_data.data
        container._values = item.values.tolist()
        container._message_listener.Modified()


def parse_unity_message(data: bytes) -> UnityMessageProto:
    """Parses a UnityMessageProto, fast where it holds float observations.

    Args:
        data: The serialized message.

    Returns:
        The message, equal to ``UnityMessageProto.FromString(data)``.
    """
    stripper = _Stripper(data)
    try:
        stripped = stripper.message()
    except _FallBackError:
        return UnityMessageProto.FromString(data)
    message = UnityMessageProto.FromString(stripped)
    if stripper.found:
        _fill(message, stripper.found)
    return message


def fast_parsing_available() -> bool:
    """Whether the fast path applies here and gives the same message as protobuf.

    False on protobuf's compiled backends (they parse fast already) and wherever the
    pure-Python container it writes into is not what it expects.
    """
    if api_implementation.Type() != "python":
        return False
    sample = UnityMessageProto()
    sample.header.status = 200
    agents = sample.unity_output.rl_output.agentInfos["Sample?team=0"]
    agent = agents.value.add(id=3, reward=0.5)
    observation = agent.observations.add(shape=[2, 3], name="sample")
    observation.float_data.data.extend([0.0, -1.5, 2.25, 1e-30, 3.0e30, 7.0])
    agent.observations.add(shape=[1], compressed_data=b"\x89PNG")
    sample.unity_output.rl_output.side_channel = b"side"
    data = sample.SerializeToString()
    try:
        parsed = parse_unity_message(data)
    except (AttributeError, TypeError):
        return False
    return parsed == UnityMessageProto.FromString(data) and parsed.SerializeToString() == data
