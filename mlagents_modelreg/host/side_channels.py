"""Side-channel messages from the trainer, and the environment parameters they carry.

Only the EnvironmentParametersChannel matters to a headless env. Engine settings (time scale,
resolution, frame rate), training analytics and unknown channels are read past and ignored.

Samplers behave as in Unity's ``EnvironmentParametersChannel``: each draws from its own
generator seeded with the seed the trainer sent. Unity draws whenever an agent reads the
parameter (typically at each episode start); the host draws once before every env step in which
some slot starts a new episode, so slots resetting in the same step share one draw.
"""

from __future__ import annotations

import logging
import struct
import uuid
from collections.abc import Callable, Iterator

import numpy as np
from mlagents_envs.side_channel.environment_parameters_channel import (
    EnvironmentParametersChannel,
)
from mlagents_envs.side_channel.incoming_message import IncomingMessage

from mlagents_modelreg.host.errors import HostError

ENVIRONMENT_PARAMETERS_CHANNEL = uuid.UUID("534c891e-810f-11ea-a9d0-822485860400")
ENGINE_CONFIGURATION_CHANNEL = uuid.UUID("e951342c-4f7e-11ea-b238-784f4387d1f7")
TRAINING_ANALYTICS_CHANNEL = uuid.UUID("b664a4a9-d86f-5a5f-95cb-e8353a7e8356")
_IGNORED_CHANNELS = frozenset({ENGINE_CONFIGURATION_CHANNEL, TRAINING_ANALYTICS_CHANNEL})

_DataType = EnvironmentParametersChannel.EnvironmentDataTypes
_SamplerType = EnvironmentParametersChannel.SamplerTypes

Sampler = Callable[[], float]
logger = logging.getLogger(__name__)


def split_messages(data: bytes) -> Iterator[tuple[uuid.UUID, bytes]]:
    """Splits the side-channel bytes of one message, as SideChannelManager packs them.

    Args:
        data: Repeated (16-byte little-endian channel uuid, int32 length, payload).

    Yields:
        (channel id, payload).

    Raises:
        HostError: The bytes are truncated.
    """
    offset = 0
    while offset < len(data):
        if offset + 20 > len(data):
            raise HostError("malformed side-channel data from the trainer: truncated header")
        channel = uuid.UUID(bytes_le=bytes(data[offset : offset + 16]))
        (length,) = struct.unpack_from("<i", data, offset + 16)
        offset += 20
        if length < 0 or offset + length > len(data):
            raise HostError(f"malformed side-channel data from the trainer: channel {channel}")
        yield channel, bytes(data[offset : offset + length])
        offset += length


def uniform_sampler(low: float, high: float, seed: int) -> Sampler:
    """U(low, high), like Unity's SamplerFactory.CreateUniformSampler."""
    rng = np.random.default_rng(seed)
    return lambda: float(rng.uniform(low, high))


def gaussian_sampler(mean: float, stddev: float, seed: int) -> Sampler:
    """N(mean, stddev), like Unity's SamplerFactory.CreateGaussianSampler.

    Raises:
        ValueError: stddev is negative.
    """
    if stddev < 0:
        raise ValueError(f"gaussian sampler with negative st_dev {stddev}")
    rng = np.random.default_rng(seed)
    return lambda: float(rng.normal(mean, stddev))


def multirange_uniform_sampler(intervals: list[float], seed: int) -> Sampler:
    """Uniform over a union of intervals, each picked in proportion to its length.

    Args:
        intervals: Flattened [min0, max0, min1, max1, ...].
        seed: Generator seed.

    Returns:
        The sampler.

    Raises:
        ValueError: There is no interval of positive total length.
    """
    bounds = np.asarray(intervals, dtype=np.float64).reshape(-1, 2)
    lengths = bounds[:, 1] - bounds[:, 0]
    if len(bounds) == 0 or lengths.sum() <= 0:
        raise ValueError(f"multirange uniform sampler without positive intervals: {intervals}")
    weights = lengths / lengths.sum()
    rng = np.random.default_rng(seed)

    def sample() -> float:
        low, high = bounds[rng.choice(len(bounds), p=weights)]
        return float(rng.uniform(low, high))

    return sample


class EnvironmentParameters:
    """The environment parameters the trainer has set, as values and samplers."""

    def __init__(self) -> None:
        """Starts with nothing set."""
        self._pending: dict[str, float] = {}
        self._samplers: dict[str, Sampler] = {}

    @property
    def has_samplers(self) -> bool:
        """Whether some parameter is drawn from a sampler."""
        return bool(self._samplers)

    def receive(self, data: bytes) -> None:
        """Reads every side-channel message of one trainer input.

        Args:
            data: The input's side_channel bytes.

        Raises:
            HostError: A message is malformed or names an unknown sampler type.
        """
        for channel, payload in split_messages(data):
            if channel == ENVIRONMENT_PARAMETERS_CHANNEL:
                self._read_parameter(IncomingMessage(payload))
            elif channel not in _IGNORED_CHANNELS:
                logger.debug("ignoring a message on unknown side channel %s", channel)

    def take_updates(self) -> dict[str, float]:
        """Values set since the last call; draws of samplers are not included.

        Returns:
            Parameter name to value.
        """
        updates, self._pending = self._pending, {}
        return updates

    def draw(self) -> dict[str, float]:
        """One draw of every sampler.

        Returns:
            Parameter name to value.
        """
        return {key: sampler() for key, sampler in self._samplers.items()}

    def _read_parameter(self, msg: IncomingMessage) -> None:
        key = msg.read_string()
        data_type = msg.read_int32()
        if data_type == _DataType.FLOAT:
            self._samplers.pop(key, None)
            self._pending[key] = msg.read_float32()
            logger.info("environment parameter %s = %s", key, self._pending[key])
            return
        if data_type != _DataType.SAMPLER:
            raise HostError(f"environment parameter {key!r}: unknown data type {data_type}")
        seed = msg.read_int32()
        sampler_type = msg.read_int32()
        try:
            if sampler_type == _SamplerType.UNIFORM:
                sampler = uniform_sampler(msg.read_float32(), msg.read_float32(), seed)
            elif sampler_type == _SamplerType.GAUSSIAN:
                sampler = gaussian_sampler(msg.read_float32(), msg.read_float32(), seed)
            elif sampler_type == _SamplerType.MULTIRANGEUNIFORM:
                sampler = multirange_uniform_sampler(msg.read_float32_list(), seed)
            else:
                raise HostError(
                    f"environment parameter {key!r}: unknown sampler type {sampler_type}"
                )
        except ValueError as error:
            raise HostError(f"environment parameter {key!r}: {error}") from error
        self._pending.pop(key, None)
        self._samplers[key] = sampler
        logger.info(
            "environment parameter %s drawn from a %s sampler",
            key,
            _SamplerType(sampler_type).name.lower(),
        )
