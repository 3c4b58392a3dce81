"""The messages a Unity build exchanges with mlagents-learn, as bytes.

Message shapes follow ``mlagents_envs.communicator_objects`` (communication version 1.5.0) and
what ``mlagents_envs.environment`` / ``rpc_utils`` read. The per-step output and input are
encoded and decoded by hand (see :mod:`mlagents_modelreg.host.wire`); the handshake uses the
generated protobuf classes.

Why by hand: the protobuf that ML-Agents 1.1.0 needs (3.20.x) has no compiled backend for
Python 3.11, and building a 12-agent step message with the generated classes costs about
1.2 ms against 14 us here, on every decision. tests/host/test_host_protocol.py checks that the
bytes parse back with the generated classes to the same message.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import cast

import numpy as np
from mlagents_envs.communicator_objects.brain_parameters_pb2 import (
    ActionSpecProto,
    BrainParametersProto,
)
from mlagents_envs.communicator_objects.capabilities_pb2 import UnityRLCapabilitiesProto
from mlagents_envs.communicator_objects.command_pb2 import STEP
from mlagents_envs.communicator_objects.header_pb2 import HeaderProto
from mlagents_envs.communicator_objects.unity_message_pb2 import UnityMessageProto
from mlagents_envs.communicator_objects.unity_output_pb2 import UnityOutputProto
from mlagents_envs.communicator_objects.unity_rl_initialization_output_pb2 import (
    UnityRLInitializationOutputProto,
)

from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.wire import (
    FIXED32,
    LENGTH_DELIMITED,
    VARINT,
    encode_varint,
    iter_fields,
    length_delimited,
    packed_varints,
    read_varint,
    tag,
    to_int32,
    varint_field,
)

COMMUNICATION_VERSION = "1.5.0"
# com.unity.ml-agents 3.0.0 is the C# package released with mlagents 1.1.0 (release 22).
PACKAGE_VERSION = "3.0.0"
STATUS_OK = 200
STATUS_CLOSED = 400
STATUS_ERROR = 500

# UnityMessageProto {header {status: 200}}: what Unity sends to ask for its first input.
EMPTY_OK_MESSAGE = length_delimited(1, varint_field(1, STATUS_OK))


def behavior_key(behavior_name: str) -> str:
    """The fully qualified behaviour name Unity uses as agentInfos key (team 0)."""
    return f"{behavior_name}?team=0"


def capabilities() -> UnityRLCapabilitiesProto:
    """What this host implements of the protocol.

    Training analytics are accepted (and ignored); uint8 images are sent as concatenated PNGs
    with a channel mapping, as Unity's camera sensors do; variable-length observations are
    never sent. Agent group ids are sent where an env has teams.
    """
    return UnityRLCapabilitiesProto(
        baseRLCapabilities=True,
        concatenatedPngObservations=True,
        compressedChannelMapping=True,
        hybridActions=True,
        trainingAnalytics=True,
        variableLengthObservation=False,
        multiAgentGroups=True,
    )


def initialization_message(name: str, log_path: str) -> bytes:
    """The first message a build sends: its name, versions and capabilities.

    Args:
        name: Academy name shown nowhere in particular.
        log_path: Where the host logs.

    Returns:
        Serialized UnityMessageProto.
    """
    init = UnityRLInitializationOutputProto(
        name=name,
        communication_version=COMMUNICATION_VERSION,
        package_version=PACKAGE_VERSION,
        log_path=log_path,
        capabilities=capabilities(),
    )
    message = UnityMessageProto(
        header=HeaderProto(status=STATUS_OK),
        unity_output=UnityOutputProto(rl_initialization_output=init),
    )
    return message.SerializeToString()


def status_message(status: int, text: str = "") -> bytes:
    """A message with only a header.

    Args:
        status: 200 (ok), 400 (closing) or 500 (error).
        text: Header message.

    Returns:
        Serialized UnityMessageProto.
    """
    return UnityMessageProto(header=HeaderProto(status=status, message=text)).SerializeToString()


def brain_parameters(
    behavior_key_: str, continuous_size: int, discrete_branches: Sequence[int]
) -> bytes:
    """The rl_initialization_output Unity attaches to a behaviour's first output with agents.

    Args:
        behavior_key_: Fully qualified behaviour name.
        continuous_size: Number of continuous actions.
        discrete_branches: Size of each discrete action branch.

    Returns:
        Serialized UnityRLInitializationOutputProto holding one BrainParametersProto;
        concatenated, several of them parse as one message holding them all.
    """
    spec = ActionSpecProto(
        num_continuous_actions=continuous_size,
        num_discrete_actions=len(discrete_branches),
        discrete_branch_sizes=list(discrete_branches),
    )
    brain = BrainParametersProto(brain_name=behavior_key_, is_training=True, action_spec=spec)
    return UnityRLInitializationOutputProto(brain_parameters=[brain]).SerializeToString()


@dataclass(frozen=True)
class InitializationInput:
    """What the trainer answers to the initialization message."""

    status: int
    seed: int
    num_areas: int
    communication_version: str
    package_version: str
    png_observations: bool = False


def decode_initialization_input(buf: bytes) -> InitializationInput:
    """Parses the trainer's answer to :func:`initialization_message`.

    Args:
        buf: Serialized UnityMessageProto.

    Returns:
        Its header status and rl_initialization_input fields; png_observations says whether
        the trainer reads concatenated PNGs with a channel mapping (as Unity checks before it
        sends compressed observations).
    """
    message = UnityMessageProto.FromString(buf)
    init = message.unity_input.rl_initialization_input
    trainer = init.capabilities
    return InitializationInput(
        status=message.header.status,
        seed=init.seed,
        num_areas=init.num_areas,
        communication_version=init.communication_version,
        package_version=init.package_version,
        png_observations=trainer.concatenatedPngObservations and trainer.compressedChannelMapping,
    )


@dataclass
class AgentActions:
    """Actions of one behaviour, one entry per agent in the trainer's order.

    Attributes:
        continuous: Per agent, the little-endian float32 bytes of its continuous actions.
        discrete: Per agent, its discrete actions.
    """

    continuous: list[bytes] = field(default_factory=list)
    discrete: list[list[int]] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.continuous)


@dataclass
class TrainerInput:
    """One message from the trainer.

    Attributes:
        status: Header status: 200 normally, 400 when the trainer closes.
        command: STEP, RESET or QUIT (command_pb2).
        side_channel: Concatenated side-channel messages.
        actions: Actions by fully qualified behaviour name, for the requested behaviours that
            have an entry.
    """

    status: int = 0
    command: int = STEP
    side_channel: bytes = b""
    actions: dict[str, AgentActions] = field(default_factory=dict)


def _decode_agent_action(buf: bytes, start: int, end: int, into: AgentActions) -> None:
    continuous: list[bytes] = []
    discrete: list[int] = []
    for number, wire_type, a, b in iter_fields(buf, start, end):
        if number == 6:  # continuous_actions: packed, or one fixed32 per value
            if wire_type in (LENGTH_DELIMITED, FIXED32):
                continuous.append(buf[a:b])
        elif number == 7:  # discrete_actions: packed, or one varint per value
            if wire_type == LENGTH_DELIMITED:
                pos = a
                while pos < b:
                    value, pos = read_varint(buf, pos)
                    discrete.append(to_int32(value))
            elif wire_type == VARINT:
                discrete.append(to_int32(a))
    into.continuous.append(continuous[0] if len(continuous) == 1 else b"".join(continuous))
    into.discrete.append(discrete)


def _decode_actions_entry(
    buf: bytes, start: int, end: int, keys: dict[bytes, str], into: dict[str, AgentActions]
) -> None:
    entry_key = b""
    value_span: tuple[int, int] | None = None
    for number, wire_type, a, b in iter_fields(buf, start, end):
        if number == 1 and wire_type == LENGTH_DELIMITED:
            entry_key = buf[a:b]
        elif number == 2 and wire_type == LENGTH_DELIMITED:
            value_span = (a, b)
    name = keys.get(entry_key)
    if name is None:
        return
    actions = AgentActions()
    if value_span is not None:
        for number, wire_type, a, b in iter_fields(buf, *value_span):
            if number == 1 and wire_type == LENGTH_DELIMITED:
                _decode_agent_action(buf, a, b, actions)
    into[name] = actions


def _decode_rl_input(
    buf: bytes, start: int, end: int, keys: dict[bytes, str], into: TrainerInput
) -> None:
    for number, wire_type, a, b in iter_fields(buf, start, end):
        if number == 1 and wire_type == LENGTH_DELIMITED:
            _decode_actions_entry(buf, a, b, keys, into.actions)
        elif number == 4 and wire_type == VARINT:
            into.command = a
        elif number == 5 and wire_type == LENGTH_DELIMITED:
            into.side_channel = buf[a:b]


def decode_trainer_input(buf: bytes, behavior_keys: dict[bytes, str]) -> TrainerInput:
    """Parses a UnityMessageProto from the trainer, keeping the actions of some behaviours.

    Args:
        buf: Serialized UnityMessageProto.
        behavior_keys: The UTF-8 fully qualified names of the behaviours whose actions to keep,
            mapped to the names under which :attr:`TrainerInput.actions` holds them (see
            :func:`action_keys`).

    Returns:
        The decoded input.

    Raises:
        HostError: The bytes are not a well-formed message.
    """
    result = TrainerInput()
    try:
        for number, wire_type, a, b in iter_fields(buf):
            if wire_type != LENGTH_DELIMITED:
                continue
            if number == 1:  # header
                for h_number, h_type, value, _ in iter_fields(buf, a, b):
                    if h_number == 1 and h_type == VARINT:
                        result.status = to_int32(value)
            elif number == 3:  # unity_input
                for i_number, i_type, ia, ib in iter_fields(buf, a, b):
                    if i_number == 1 and i_type == LENGTH_DELIMITED:
                        _decode_rl_input(buf, ia, ib, behavior_keys, result)
    except IndexError as error:
        raise HostError("malformed message from the trainer: truncated") from error
    return result


def action_keys(behaviors: Sequence[str]) -> dict[bytes, str]:
    """The ``behavior_keys`` of :func:`decode_trainer_input` for behaviour names (team 0).

    Args:
        behaviors: Behaviour names.

    Returns:
        Each behaviour's fully qualified name in UTF-8, mapped to the behaviour name.
    """
    return {behavior_key(name).encode(): name for name in behaviors}


@dataclass(frozen=True)
class ObservationHeader:
    """The constant part of one observation of every agent.

    Attributes:
        shape: Shape as the trainer sees it (channels first for images).
        dimension_properties: One DimensionProperty value per dimension.
        name: Sensor name.
        png: Sent as concatenated PNGs (a channels-first uint8 image), not as floats.
    """

    shape: tuple[int, ...]
    dimension_properties: tuple[int, ...]
    name: str
    png: bool = False

    @property
    def channel_mapping(self) -> tuple[int, ...]:
        """compressed_channel_mapping of a PNG observation: the padding channels are -1.

        The channels travel three at a time as RGB PNGs; ML-Agents maps PNG channel i to
        observation channel mapping[i] and drops those mapped to -1.
        """
        channels = self.shape[0]
        padded = 3 * math.ceil(channels / 3)
        return tuple(c if c < channels else -1 for c in range(padded))

    @property
    def size(self) -> int:
        """Number of floats."""
        return math.prod(self.shape)


# AgentInfoProto fields: reward (7, float), done (8), max_step_reached (9), id (10),
# observations (13), group_id (14). Zero values are omitted, as proto3 does.
_REWARD_KEY = tag(7, FIXED32)
_ID_KEY = tag(10, VARINT)
_GROUP_KEY = tag(14, VARINT)
_FLAG_BYTES = (b"", varint_field(8, 1), varint_field(9, 1), varint_field(8, 1) + varint_field(9, 1))
_LIST_ENTRY_KEY = tag(1, LENGTH_DELIMITED)
_OBSERVATION_KEY = tag(13, LENGTH_DELIMITED)  # AgentInfoProto.observations
_COMPRESSED_DATA_KEY = tag(3, LENGTH_DELIMITED)  # ObservationProto.compressed_data
COMPRESSION_PNG = 1  # CompressionTypeProto.PNG


def output_message(entries: Sequence[bytes], side_channel: bytes = b"", init: bytes = b"") -> bytes:
    """The UnityMessageProto of one step, from its encoded agentInfos entries.

    Args:
        entries: Per behaviour, :meth:`StepEncoder.entry`'s bytes.
        side_channel: Side-channel bytes for the trainer.
        init: Serialized UnityRLInitializationOutputProto (brain parameters), or empty.

    Returns:
        Serialized UnityMessageProto.
    """
    tail = length_delimited(3, side_channel) if side_channel else b""  # rl_output.side_channel
    rl_output_len = sum(len(e) for e in entries) + len(tail)
    init_part = length_delimited(2, init) if init else b""
    output_len = 1 + len(encode_varint(rl_output_len)) + rl_output_len + len(init_part)
    head = (
        EMPTY_OK_MESSAGE
        + b"\x12"  # UnityMessageProto.unity_output (2)
        + encode_varint(output_len)
        + b"\x0a"  # UnityOutputProto.rl_output (1)
        + encode_varint(rl_output_len)
    )
    return b"".join([head, *entries, tail, init_part])


class StepEncoder:
    """Writes the agentInfos entry that reports the agents of one behaviour.

    Observation headers are encoded once; per step only rewards, flags, ids, group ids and the
    observations are written: raw float32 rows, or for PNG observations each agent's
    concatenated PNGs. The behaviour's brain parameters are handed out once, for the first
    output that reports one of its agents.
    """

    def __init__(
        self,
        behavior_key_: str,
        observations: Sequence[ObservationHeader],
        brain_parameters_: bytes,
    ) -> None:
        """Precomputes the constant bytes.

        Args:
            behavior_key_: Fully qualified behaviour name.
            observations: The behaviour's observations, in order.
            brain_parameters_: Serialized UnityRLInitializationOutputProto for the first output.
        """
        self._key_part = length_delimited(1, behavior_key_.encode())
        # Per observation: for floats (prefix up to the values, bytes per agent), for PNGs
        # (the fields before compressed_data, 0).
        self._observations: list[tuple[bytes, int]] = []
        float_bytes = 0
        for obs in observations:
            head = (
                packed_varints(1, obs.shape)
                + packed_varints(6, obs.dimension_properties)
                + length_delimited(8, obs.name.encode())
            )
            if obs.png:
                head += varint_field(2, COMPRESSION_PNG) + packed_varints(5, obs.channel_mapping)
                self._observations.append((head, 0))
                continue
            n_bytes = 4 * obs.size
            float_data_head = tag(1, LENGTH_DELIMITED) + encode_varint(n_bytes)
            head += (
                tag(4, LENGTH_DELIMITED) + encode_varint(len(float_data_head) + n_bytes)
            ) + float_data_head
            prefix = tag(13, LENGTH_DELIMITED) + encode_varint(len(head) + n_bytes) + head
            self._observations.append((prefix, n_bytes))
            float_bytes += len(prefix) + n_bytes
        self._float_obs_bytes = float_bytes
        self._pending_init = brain_parameters_

    def take_brain_parameters(self) -> bytes:
        """The brain parameters the first time, then b"" (they ride on one output only)."""
        init, self._pending_init = self._pending_init, b""
        return init

    def entry(
        self,
        rewards: np.ndarray,
        done: np.ndarray,
        max_step_reached: np.ndarray,
        agent_ids: Sequence[int],
        observations: Sequence[bytes | Sequence[bytes]],
        group_ids: Sequence[int] | None = None,
    ) -> bytes:
        """Encodes the UnityRLOutputProto.agentInfos entry of this behaviour.

        Args:
            rewards: (n,) rewards.
            done: (n,) bool, episode ended.
            max_step_reached: (n,) bool, episode ended by truncation.
            agent_ids: n agent ids, nonnegative.
            observations: Per observation, the C-ordered float32 little-endian bytes of all n
                agents' values, or for a PNG observation the n agents' concatenated PNGs.
            group_ids: n group ids (nonnegative, 0 for none), or None for all 0.

        Returns:
            The serialized map entry, field tag included.
        """
        reward_bytes = np.asarray(rewards, dtype="<f4").tobytes()
        flags = (
            np.asarray(done, dtype=np.int8) + 2 * np.asarray(max_step_reached, np.int8)
        ).tolist()
        groups = None if group_ids is None else list(group_ids)
        obs_parts = list(zip(self._observations, observations, strict=True))
        parts: list[bytes] = []
        append = parts.append
        list_len = 0
        for i, agent_id in enumerate(agent_ids):
            scalars = _REWARD_KEY + reward_bytes[4 * i : 4 * i + 4] + _FLAG_BYTES[flags[i]]
            if agent_id:
                scalars += _ID_KEY + encode_varint(agent_id)
            if groups is not None and groups[i]:
                scalars += _GROUP_KEY + encode_varint(groups[i])
            agent_parts: list[bytes] = []
            obs_bytes = self._float_obs_bytes
            for (prefix, row_bytes), rows in obs_parts:
                if row_bytes:
                    values = cast(bytes, rows)
                    agent_parts += (prefix, values[i * row_bytes : (i + 1) * row_bytes])
                    continue
                image = cast(Sequence[bytes], rows)[i]
                data_field = _COMPRESSED_DATA_KEY + encode_varint(len(image))
                observation_len = len(prefix) + len(data_field) + len(image)
                observation_key = _OBSERVATION_KEY + encode_varint(observation_len)
                agent_parts += (observation_key, prefix, data_field, image)
                obs_bytes += len(observation_key) + observation_len
            body_len = len(scalars) + obs_bytes
            head = _LIST_ENTRY_KEY + encode_varint(body_len) + scalars
            append(head)
            parts += agent_parts
            list_len += len(head) + obs_bytes

        list_head = b"\x12" + encode_varint(list_len)  # AgentInfosEntry.value (2)
        entry_len = len(self._key_part) + len(list_head) + list_len
        # UnityRLOutputProto.agentInfos (2)
        return b"".join([b"\x12", encode_varint(entry_len), self._key_part, list_head, *parts])

    def encode(
        self,
        rewards: np.ndarray,
        done: np.ndarray,
        max_step_reached: np.ndarray,
        agent_ids: Sequence[int],
        observations: Sequence[bytes],
        side_channel: bytes = b"",
        group_ids: Sequence[int] | None = None,
    ) -> bytes:
        """Encodes a whole output message that reports this behaviour alone.

        Args:
            rewards: (n,) rewards.
            done: (n,) bool, episode ended.
            max_step_reached: (n,) bool, episode ended by truncation.
            agent_ids: n agent ids, nonnegative.
            observations: Per observation, the float32 bytes of all n agents' values, or the n
                agents' concatenated PNGs.
            side_channel: Side-channel bytes for the trainer.
            group_ids: n group ids, or None for all 0.

        Returns:
            Serialized UnityMessageProto (with the brain parameters the first time).
        """
        entry = self.entry(rewards, done, max_step_reached, agent_ids, observations, group_ids)
        return output_message([entry], side_channel, self.take_brain_parameters())
