"""How a behaviour's gymnasium spaces look to ML-Agents, and the conversions per step.

Observations: a rank-1 Box is a vector observation; a rank-3 Box is an (H, W, C) image, sent
channels-first as ML-Agents' visual encoders expect, and scaled to [0, 1] when its dtype is
uint8 (Unity sends camera pixels that way). A uint8 image goes as lossless PNGs, three channels
to a PNG, as Unity's camera sensors send it (ML-Agents decodes them to the values / 255 that
the float path also sends, bit for bit), unless the trainer cannot read them or
MLAGENTS_MODELREG_FAST_TRANSPORT is 0. A Tuple of such Boxes gives several observations in
order. Actions: Box (rank 1) is continuous, Discrete is one branch, MultiDiscrete (rank 1) one
branch per entry. Continuous actions reach the env unscaled, as ML-Agents produces them.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces
from mlagents_envs.base_env import DimensionProperty
from PIL import Image

from mlagents_modelreg.host.behaviors import BehaviorSpaces
from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.protocol import AgentActions, ObservationHeader

_NUMERIC_KINDS = "biuf"
_UINT8_DIVISOR = 255.0
PNG_COMPRESS_LEVEL = 1  # zlib level: lossless at every level; 1 encodes fastest


def encode_png_channels(image: np.ndarray) -> bytes:
    """One agent's (H, W, C) uint8 image as concatenated RGB PNGs, channels zero-padded to 3s.

    Args:
        image: The image.

    Returns:
        The PNGs, one per three channels, back to back (ML-Agents' concatenated PNGs).
    """
    height, width, channels = image.shape
    padded = -(-channels // 3) * 3
    if padded != channels:
        image = np.concatenate([image, np.zeros((height, width, padded - channels), np.uint8)], 2)
    out = io.BytesIO()
    for first in range(0, padded, 3):
        rgb = np.ascontiguousarray(image[:, :, first : first + 3])
        Image.fromarray(rgb, "RGB").save(out, format="PNG", compress_level=PNG_COMPRESS_LEVEL)
    return out.getvalue()


def _describe(space: object) -> str:
    return f"{type(space).__name__} {space}"


@dataclass(frozen=True)
class ObservationAdapter:
    """Turns one batched observation into the float32 rows the trainer reads.

    Attributes:
        index: Position among the behaviour's observations.
        shape: Per-agent shape as the env returns it.
        header: What the trainer is told about it.
        visual: Whether it is an (H, W, C) image.
        divisor: The values are divided by it (255 for uint8 images).
    """

    index: int
    shape: tuple[int, ...]
    header: ObservationHeader
    visual: bool
    divisor: float

    def rows(self, behavior: str, batch: object, count: int) -> bytes | list[bytes]:
        """Validates a batch and returns what the trainer is sent of it.

        Args:
            behavior: Behaviour name, for error messages.
            batch: What the env returned for this observation.
            count: Number of reported agents.

        Returns:
            count * header.size little-endian float32 values, agent after agent; for a PNG
            observation (header.png) each agent's concatenated PNGs.

        Raises:
            HostError: The batch is not a numeric array of shape (count, *shape), or a PNG
                observation holds values that are not integers from 0 to 255.
        """
        if not isinstance(batch, np.ndarray):
            raise HostError(
                f"behaviour {behavior!r}: observation {self.index}: expected a numpy array, "
                f"got a {type(batch).__name__}"
            )
        expected = (count, *self.shape)
        if batch.shape != expected:
            raise HostError(
                f"behaviour {behavior!r}: observation {self.index}: expected shape {expected}, "
                f"got {batch.shape}"
            )
        if batch.dtype.kind not in _NUMERIC_KINDS:
            raise HostError(
                f"behaviour {behavior!r}: observation {self.index}: expected a numeric dtype, "
                f"got {batch.dtype}"
            )
        if batch.dtype.kind == "f" and not np.isfinite(batch).all():
            slots = np.flatnonzero(~np.isfinite(batch.reshape(count, -1)).all(axis=1))
            raise HostError(
                f"behaviour {behavior!r}: expected finite observations, got NaN or infinite "
                f"values in observation {self.index} of agent slot(s) {slots[:10].tolist()}"
            )
        if self.header.png:
            return [encode_png_channels(image) for image in self._uint8(behavior, batch)]
        if self.visual:
            batch = batch.transpose(0, 3, 1, 2)
        values = batch.astype("<f4", copy=False)
        if self.divisor != 1.0:
            values = values / np.float32(self.divisor)  # as ML-Agents' PNG decoder divides
        return np.ascontiguousarray(values).tobytes()

    def _uint8(self, behavior: str, batch: np.ndarray) -> np.ndarray:
        if batch.dtype == np.uint8:
            return batch
        exact = batch.astype(np.uint8)
        if not np.array_equal(exact, batch):
            raise HostError(
                f"behaviour {behavior!r}: observation {self.index} (a uint8 image): expected "
                f"integers from 0 to 255, got values from {batch.min()} to {batch.max()} "
                f"({batch.dtype})"
            )
        return exact


def _observation_adapter(
    behavior: str, index: int, space: object, name: str, png: bool
) -> ObservationAdapter:
    if not isinstance(space, spaces.Box):
        raise HostError(
            f"behaviour {behavior!r}: observation space: expected a Box or a Tuple of Boxes, "
            f"got {_describe(space)}"
        )
    shape = tuple(int(d) for d in space.shape)
    if len(shape) == 1 and shape[0] > 0:
        default_name = f"VectorSensor_size{shape[0]}"  # Unity's name for a vector sensor
        header = ObservationHeader(shape, (int(DimensionProperty.NONE),), name or default_name)
        return ObservationAdapter(index, shape, header, visual=False, divisor=1.0)
    if len(shape) == 3 and min(shape) > 0:
        height, width, channels = shape
        translational = int(DimensionProperty.TRANSLATIONAL_EQUIVARIANCE)
        uint8 = space.dtype == np.uint8
        header = ObservationHeader(
            (channels, height, width),
            (int(DimensionProperty.NONE), translational, translational),
            name or "CameraSensor",
            png=png and uint8,
        )
        divisor = _UINT8_DIVISOR if uint8 else 1.0
        return ObservationAdapter(index, shape, header, visual=True, divisor=divisor)
    raise HostError(
        f"behaviour {behavior!r}: observation space: expected a Box of rank 1 (vector) or "
        f"rank 3 (H, W, C image) and no empty dimension, got {_describe(space)}"
    )


@dataclass(frozen=True)
class ActionAdapter:
    """Turns the trainer's actions for the deciding agents into one batched env action.

    Attributes:
        continuous_size: Number of continuous actions (Box).
        discrete_branches: Branch sizes (Discrete, MultiDiscrete).
        dtype: Dtype of the env's action array.
        start: Offsets added to discrete actions (gymnasium's ``start``).
        squeeze: Discrete (one branch): the env takes shape (agents,).
    """

    continuous_size: int
    discrete_branches: tuple[int, ...]
    dtype: np.dtype
    start: np.ndarray
    squeeze: bool

    def placeholder(self, count: int) -> np.ndarray:
        """The action of agents that got none: zeros, or each branch's ``start``.

        Args:
            count: Number of agents.

        Returns:
            The batched placeholder action.
        """
        if self.continuous_size:
            out = np.zeros((count, self.continuous_size), dtype=self.dtype)
        else:
            out = np.tile(self.start, (count, 1))
        return out[:, 0] if self.squeeze else out

    def decode(self, behavior: str, actions: AgentActions | None, count: int) -> np.ndarray:
        """The trainer's actions for `count` deciding agents, batched for the env.

        Args:
            behavior: Behaviour name, for error messages.
            actions: The trainer's actions, one per deciding agent; None if it sent none.
            count: Number of deciding agents.

        Returns:
            The batched action, ``placeholder(count)`` when the trainer sent none.

        Raises:
            HostError: The trainer sent the wrong number or size of actions.
        """
        if actions is None or not len(actions):
            return self.placeholder(count)
        if len(actions) != count:
            raise HostError(
                f"behaviour {behavior!r}: trainer actions: expected one for each of the "
                f"{count} agents that requested a decision, got {len(actions)}"
            )
        if self.continuous_size:
            return self._continuous(behavior, actions).astype(self.dtype, copy=False)
        values = self._discrete(behavior, actions) + self.start
        return values[:, 0] if self.squeeze else values

    def _continuous(self, behavior: str, actions: AgentActions) -> np.ndarray:
        n_bytes = 4 * self.continuous_size
        if any(len(a) != n_bytes for a in actions.continuous):
            sizes = sorted({len(a) // 4 for a in actions.continuous})
            raise HostError(
                f"behaviour {behavior!r}: expected {self.continuous_size} continuous actions "
                f"per agent, got {sizes}"
            )
        values = np.frombuffer(b"".join(actions.continuous), dtype="<f4")
        return values.reshape(len(actions), self.continuous_size)

    def _discrete(self, behavior: str, actions: AgentActions) -> np.ndarray:
        branches = len(self.discrete_branches)
        if any(len(a) != branches for a in actions.discrete):
            sizes = sorted({len(a) for a in actions.discrete})
            raise HostError(
                f"behaviour {behavior!r}: expected {branches} discrete actions per agent, "
                f"got {sizes}"
            )
        values = np.array(actions.discrete, dtype=np.int64).reshape(len(actions), branches)
        if (values < 0).any() or (values >= np.array(self.discrete_branches)).any():
            raise HostError(
                f"behaviour {behavior!r}: expected discrete actions from 0 to branch size - 1 "
                f"for branches {self.discrete_branches}, got values from {values.min()} to "
                f"{values.max()}"
            )
        return values


def _action_adapter(behavior: str, space: object) -> ActionAdapter:
    if isinstance(space, spaces.Box) and len(space.shape) == 1 and space.shape[0] > 0:
        return ActionAdapter(int(space.shape[0]), (), space.dtype, np.zeros(0, np.int64), False)
    if isinstance(space, spaces.Discrete):
        start = np.array([int(space.start)], dtype=np.int64)
        return ActionAdapter(0, (int(space.n),), np.dtype(np.int64), start, True)
    if isinstance(space, spaces.MultiDiscrete) and len(space.nvec.shape) == 1:
        branches = tuple(int(n) for n in space.nvec)
        start = np.asarray(space.start, dtype=np.int64)
        return ActionAdapter(0, branches, np.dtype(np.int64), start, False)
    raise HostError(
        f"behaviour {behavior!r}: action space: expected a rank-1 Box, a Discrete or a rank-1 "
        f"MultiDiscrete, got {_describe(space)}"
    )


@dataclass(frozen=True)
class BehaviorAdapter:
    """Everything the host needs to present one behaviour's spaces to ML-Agents.

    Attributes:
        behavior: Behaviour name.
        observations: One adapter per observation.
        actions: The action adapter.
        tuple_observation: The observation space is a Tuple.
    """

    behavior: str
    observations: tuple[ObservationAdapter, ...]
    actions: ActionAdapter
    tuple_observation: bool

    @classmethod
    def from_spaces(
        cls, behavior_spaces: BehaviorSpaces, *, png_images: bool = False
    ) -> BehaviorAdapter:
        """Derives the adapter of one behaviour's spaces.

        Args:
            behavior_spaces: The behaviour's name and spaces.
            png_images: Send uint8 images as PNGs (the trainer must read them).

        Returns:
            The adapter.

        Raises:
            HostError: A space is unsupported.
        """
        behavior = behavior_spaces.name
        space = behavior_spaces.observation_space
        names = behavior_spaces.observation_names
        if isinstance(space, spaces.Tuple):
            members: Sequence[object] = space.spaces
            is_tuple = True
        else:
            members = (space,)
            is_tuple = False
        if not members:
            raise HostError(
                f"behaviour {behavior!r}: observation space: expected a Tuple of one or more "
                "Boxes, got an empty Tuple"
            )
        observations = tuple(
            _observation_adapter(
                behavior, i, member, names[i] if i < len(names) else "", png_images
            )
            for i, member in enumerate(members)
        )
        observations = _unique_names(observations)
        adapter = _action_adapter(behavior, behavior_spaces.action_space)
        return cls(behavior, observations, adapter, is_tuple)

    def observation_rows(self, obs: object, count: int) -> list[bytes | list[bytes]]:
        """Validates a batched observation and returns what the trainer is sent of each.

        Args:
            obs: What env.reset or env.step returned as observation.
            count: Agents in the batch.

        Returns:
            Per observation, ObservationAdapter.rows.

        Raises:
            HostError: The observation does not match the observation space.
        """
        if self.tuple_observation:
            if not isinstance(obs, tuple | list) or len(obs) != len(self.observations):
                raise HostError(
                    f"behaviour {self.behavior!r}: expected a tuple of {len(self.observations)} "
                    f"observation arrays, got {type(obs).__name__}"
                )
            batches: Sequence[object] = obs
        else:
            batches = (obs,)
        return [
            adapter.rows(self.behavior, batch, count)
            for adapter, batch in zip(self.observations, batches, strict=True)
        ]


def _unique_names(observations: tuple[ObservationAdapter, ...]) -> tuple[ObservationAdapter, ...]:
    """Suffixes repeated sensor names with the observation index, so each name is unique."""
    seen = [o.header.name for o in observations]
    if len(set(seen)) == len(seen):
        return observations
    renamed = []
    for obs in observations:
        header = obs.header
        if seen.count(header.name) > 1:
            header = ObservationHeader(
                header.shape, header.dimension_properties, f"{header.name}_{obs.index}", header.png
            )
        renamed.append(ObservationAdapter(obs.index, obs.shape, header, obs.visual, obs.divisor))
    return tuple(renamed)
