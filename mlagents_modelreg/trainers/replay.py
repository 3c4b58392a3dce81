"""Replay buffers that sample mini-batches with numpy instead of Python loops.

ML-Agents' `AgentBuffer.sample_mini_batch` gathers every sampled entry of every field in
Python; in an off-policy run on this project's stand-ins it takes more than half of the
training time (3DBallHard, batch 256: 390 s of 920 s). This buffer keeps a numpy copy of each
field, extended as the field grows at its end and rebuilt after a truncation, and gathers
with one fancy index per field. It is an AgentBuffer in every other respect (ML-Agents
appends to it, truncates it, saves and loads it as usual), and for the same numpy random
state it returns exactly the mini-batch that AgentBuffer would.

Observation fields are held once each, compactly (mlagents_modelreg.trainers.replay_storage), and a
buffer that would not fit in memory stops the run when its first rows show how large a
transition is, before any update, with the bytes it needs and the largest size that fits.

PrioritizedAgentBuffer adds proportional prioritized replay (Schaul et al. 2016) on top,
for dqn_modelreg; ML-Agents has none.
"""

from __future__ import annotations

from typing import Any, BinaryIO, Optional

import h5py
import numpy as np
from mlagents.trainers.buffer import (
    AgentBuffer,
    AgentBufferField,
    AgentBufferKey,
    ObservationKeyPrefix,
)
from mlagents.trainers.exception import TrainerConfigError, UnityTrainerException
from mlagents_envs.logging_util import get_logger

from mlagents_modelreg.trainers import multistep
from mlagents_modelreg.trainers.replay_storage import NextObservationField, ObservationField
from mlagents_modelreg.trainers.system_memory import available_memory_bytes

logger = get_logger(__name__)

DEFAULT_CAPACITY = 1_000_000
#: HDF5 attribute of a saved replay buffer: the trainer step it was saved at.
SAVED_AT_STEP = "mlagents_modelreg_saved_at_step"
_LIST_ENTRY_OVERHEAD = 112  # bytes of a small numpy array object in ML-Agents' list fields


class _FieldMirror:
    """A numpy copy of one AgentBufferField, valid while the field only grows at its end.

    The buffer drops its mirrors when it truncates, empties or loads its fields; the checks
    of the first and last entry are a second guard (they cannot see a truncation whose
    entries are singletons such as True).
    """

    def __init__(self) -> None:
        self._storage: Optional[np.ndarray] = None
        self._length = 0
        self._first: Any = None
        self._last: Any = None

    def _extends_mirrored(self, field: AgentBufferField) -> bool:
        # The mirror holds references to the entries it checks, so `is` cannot be fooled by
        # a reused id; ML-Agents only appends to, truncates or clears the update buffer.
        # The raw entries: AgentBufferField wraps a list entry in a new object at each access.
        return (
            self._storage is not None
            and 0 < self._length <= len(field)
            and list.__getitem__(field, 0) is self._first
            and list.__getitem__(field, self._length - 1) is self._last
        )

    def _append(self, rows: np.ndarray, length: int) -> bool:
        assert self._storage is not None
        if rows.shape[1:] != self._storage.shape[1:] or object in (rows.dtype, self._storage.dtype):
            return False
        if not np.can_cast(rows.dtype, self._storage.dtype, casting="safe"):
            # Rows loaded from a saved buffer are float32, while a trainer appends Python
            # floats (float64): widen once, to the dtype the whole field converts to, instead
            # of rebuilding the whole mirror at every sample from then on.
            self._storage = self._storage.astype(np.result_type(self._storage.dtype, rows.dtype))
        if length > len(self._storage):
            grown = np.empty(
                (max(length, 2 * len(self._storage)), *rows.shape[1:]), self._storage.dtype
            )
            grown[: self._length] = self._storage[: self._length]
            self._storage = grown
        self._storage[self._length : length] = rows
        return True

    def array(self, field: AgentBufferField) -> np.ndarray:
        """The field as one array of shape (len(field), *entry shape)."""
        length = len(field)
        appended = False
        if self._extends_mirrored(field):
            appended = length == self._length or self._append(
                np.asarray(list.__getitem__(field, slice(self._length, length))), length
            )
        if not appended:
            self._storage = np.asarray(list(field))
        self._length = length
        self._first = list.__getitem__(field, 0)
        self._last = list.__getitem__(field, length - 1)
        assert self._storage is not None
        return self._storage[:length]


class MirroredAgentBuffer(AgentBuffer):
    """AgentBuffer whose observations are stored compactly and that samples with numpy.

    Args:
        capacity: The trainer's buffer_size: observation fields preallocate up to it, and
            the memory check is made for it.
    """

    def __init__(self, capacity: int = DEFAULT_CAPACITY) -> None:
        super().__init__()
        self._mirrors: dict[Any, _FieldMirror] = {}
        self.capacity = capacity
        self._memory_checked_for: Optional[tuple[int, ...]] = None
        #: The trainer step the loaded file was saved at (None: not loaded, or a file
        #: written before 2026-12-18 or by ML-Agents' own buffer).
        self.saved_at_step: Optional[int] = None

    def __getitem__(self, key: AgentBufferKey) -> AgentBufferField:
        if key not in self._fields and isinstance(key, tuple):
            prefix, index = key[0], key[1]
            if prefix is ObservationKeyPrefix.OBSERVATION:
                self._fields[key] = ObservationField(self.capacity)
            elif prefix is ObservationKeyPrefix.NEXT_OBSERVATION:
                observations = self[(ObservationKeyPrefix.OBSERVATION, index)]
                assert isinstance(observations, ObservationField)
                self._fields[key] = NextObservationField(self.capacity, observations)
        return super().__getitem__(key)

    def bytes_per_transition(self) -> int:
        """Estimated bytes one transition takes, from the rows stored so far."""
        total = 0
        for field in self._fields.values():
            if isinstance(field, NextObservationField):
                continue  # refers to the next observation row, or a rare copy of its own
            if isinstance(field, ObservationField):
                total += field.row_bytes
            elif len(field) and not field.contains_lists:
                entry = np.asarray(list.__getitem__(field, 0))
                total += 2 * (entry.nbytes + _LIST_ENTRY_OVERHEAD)  # list entry + mirror
        return total

    def check_memory(self) -> None:
        """Stops the run if a buffer of `capacity` transitions would not fit in memory.

        A buffer that fits says in the log how much it will take and how much is available.

        Checked again whenever the observations' storage changes (their first rows, or a
        wider dtype).

        Raises:
            TrainerConfigError: The buffer would need more memory than is available.
        """
        layout = tuple(
            f.row_bytes for f in self._fields.values() if isinstance(f, ObservationField)
        )
        if layout == self._memory_checked_for or not any(layout):
            return
        self._memory_checked_for = layout
        per_transition = self.bytes_per_transition()
        needed = per_transition * self.capacity
        held = per_transition * self.num_experiences
        available = available_memory_bytes()
        planned = (
            f"{self.capacity} transitions (buffer_size, or max_steps if fewer) of "
            f"{per_transition / 1024:.1f} KiB ({needed / 2**30:.2f} GiB)"
        )
        if available is None:
            logger.info(f"Replay buffer: {planned}; available memory unknown, not checked")
            return
        if needed <= available + held:
            logger.info(
                f"Replay buffer: {planned} fits in the {(available + held) / 2**30:.1f} GiB "
                "available (this buffer alone)"
            )
            return
        fits = int((available + held) // max(1, per_transition))
        raise TrainerConfigError(
            f"hyperparameters.buffer_size: expected a replay buffer that fits in memory, got "
            f"{self.capacity} transitions (buffer_size, or max_steps if fewer) of "
            f"{per_transition / 1024:.1f} KiB "
            f"({needed / 2**30:.1f} GiB) where {(available + held) / 2**30:.1f} GiB is "
            f"available; the largest buffer_size that fits is about {fits}"
        )

    def truncate(self, max_length: int, sequence_length: int = 1) -> None:
        """AgentBuffer.truncate: keeps the newest max_length transitions."""
        current_length = self.num_experiences
        max_length -= max_length % sequence_length
        if current_length <= max_length:
            return
        self._mirrors.clear()
        for key in list(self.keys()):
            field = self[key]
            if isinstance(field, ObservationField):
                field.drop_oldest(current_length - max_length)
            else:
                field[:] = field[current_length - max_length :]

    def reset_agent(self) -> None:
        """AgentBuffer.reset_agent: empties every field (and the numpy copies)."""
        super().reset_agent()
        self._mirrors.clear()

    def save_to_file(self, file_object: BinaryIO, *, step: Optional[int] = None) -> None:
        """AgentBuffer.save_to_file: the same HDF5 layout (float32 per field).

        Args:
            file_object: The open file.
            step: The trainer step the buffer is saved at, kept as the file's attribute
                `SAVED_AT_STEP` (ML-Agents' loader ignores it).
        """
        with h5py.File(file_object, "w") as write_file:
            if step is not None:
                write_file.attrs[SAVED_AT_STEP] = step
            for key, field in self.items():
                write_file.create_dataset(
                    self._encode_key(key),
                    data=np.asarray(field, dtype=np.float32),
                    dtype="f",
                    compression="gzip",
                )

    def load_from_file(self, file_object: BinaryIO) -> None:
        """AgentBuffer.load_from_file, into compact observation fields."""
        self._mirrors.clear()
        with h5py.File(file_object, "r") as read_file:
            saved_at = read_file.attrs.get(SAVED_AT_STEP)
            self.saved_at_step = None if saved_at is None else int(saved_at)
            keys = {encoded: self._decode_key(encoded) for encoded in read_file}
            for key in keys.values():  # replaced, as ML-Agents replaces them
                self._fields.pop(key, None)
            for encoded, key in keys.items():
                self[key].extend(read_file[encoded][()])
        self.check_memory()

    def sample_mini_batch(self, batch_size: int, sequence_length: int = 1) -> AgentBuffer:
        """A uniformly sampled mini-batch, as AgentBuffer.sample_mini_batch returns it."""
        if sequence_length != 1:
            return super().sample_mini_batch(batch_size, sequence_length)
        indices = np.random.randint(self.num_experiences, size=batch_size)
        return self._gather(indices, AgentBuffer())

    def _gather(self, indices: np.ndarray, mini_batch: AgentBuffer) -> AgentBuffer:
        self.check_memory()
        for key, field in self.items():
            if len(field) == 0:
                mini_batch[key].set([])
                continue
            if isinstance(field, ObservationField):
                mini_batch[key].set(list(field.gather(indices)))
                continue
            if field.contains_lists:
                # Group observations and actions: a (usually empty) list per step.
                mini_batch[key].set([list.__getitem__(field, index) for index in indices])
                continue
            mini_batch[key].set(list(self._array(key)[indices]))
        if multistep.OFFSET_KEY in self and len(self[multistep.OFFSET_KEY]) > 0:
            self._gather_lookahead(indices, mini_batch)
        return mini_batch

    def _array(self, key: AgentBufferKey) -> np.ndarray:
        return self._mirrors.setdefault(key, _FieldMirror()).array(self[key])

    def _gather_lookahead(self, indices: np.ndarray, mini_batch: AgentBuffer) -> None:
        # n-step returns: the observation after the lookahead's last row, found by its
        # offset within the contiguous rows of its trajectory.
        lookahead = indices + self._array(multistep.OFFSET_KEY)[indices].astype(np.int64)
        if len(lookahead) and lookahead.max() >= self.num_experiences:
            raise UnityTrainerException(
                "n_step: expected lookahead rows inside the replay buffer, got row "
                f"{lookahead.max()} of {self.num_experiences}"
            )
        for key in list(self.keys()):
            if isinstance(key, tuple) and key[0] is ObservationKeyPrefix.NEXT_OBSERVATION:
                field = self[key]
                next_observations = (
                    field.gather(lookahead)
                    if isinstance(field, ObservationField)
                    else self._array(key)[lookahead]
                )
                mini_batch[multistep.next_observation_key(key[1])].set(list(next_observations))

    @staticmethod
    def _decode_key(encoded_key: str) -> AgentBufferKey:
        """ML-Agents' key decoding, plus the n-step fields (for `save_replay_buffer`)."""
        return multistep.decode_key(encoded_key) or AgentBuffer._decode_key(encoded_key)


class PrioritizedMiniBatch(AgentBuffer):
    """A mini-batch drawn by PrioritizedAgentBuffer, with what the optimizer needs.

    Attributes:
        indices: The buffer rows the batch holds, in order.
        importance_weights: (N * P(i)) ** -beta per row, divided by the largest weight any
            row of the buffer could get, so all are <= 1.
    """

    def __init__(
        self, indices: np.ndarray, importance_weights: np.ndarray, source: PrioritizedAgentBuffer
    ) -> None:
        super().__init__()
        self.indices = indices
        self.importance_weights = importance_weights
        self._source = source

    def update_priorities(self, td_errors: np.ndarray) -> None:
        """Gives each sampled row the priority |TD error| + epsilon."""
        self._source.update_priorities(self.indices, td_errors)


class PrioritizedAgentBuffer(MirroredAgentBuffer):
    """Proportional prioritized replay: P(i) = p_i ** alpha / sum_k p_k ** alpha.

    New rows get the largest priority seen so far, so each is replayed soon at least once;
    after an update the optimizer sets the sampled rows' priorities to |TD error| + epsilon.
    Priorities follow ML-Agents' appends (at the end) and truncations (from the front). They
    are not saved with the replay buffer (`save_replay_buffer`): a loaded buffer starts with
    equal priorities. Sampling is O(buffer size) per batch with numpy (about 0.1 ms at 100k
    rows), so no sum tree is needed at ML-Agents' buffer sizes.

    Args:
        alpha: Priority exponent (0 gives uniform sampling).
        beta: Importance-sampling exponent; the trainer raises it towards 1 as it trains.
        epsilon: Added to |TD error|.
    """

    def __init__(
        self, *, alpha: float, beta: float, epsilon: float, capacity: int = DEFAULT_CAPACITY
    ) -> None:
        super().__init__(capacity)
        self.alpha = alpha
        self.beta = beta
        self.epsilon = epsilon
        self._priorities = np.zeros(0)
        self._max_priority = 1.0

    def _synced_priorities(self) -> np.ndarray:
        missing = self.num_experiences - len(self._priorities)
        if missing > 0:
            self._priorities = np.concatenate(
                [self._priorities, np.full(missing, self._max_priority)]
            )
        elif missing < 0:  # rows dropped from the front other than by truncate()
            self._priorities = self._priorities[-missing:]
        return self._priorities

    def priorities(self) -> np.ndarray:
        """The current priority of every row (a copy)."""
        return self._synced_priorities().copy()

    def sample_mini_batch(self, batch_size: int, sequence_length: int = 1) -> AgentBuffer:
        """A mini-batch drawn in proportion to priority ** alpha, with its IS weights."""
        if sequence_length != 1:
            raise UnityTrainerException(
                "prioritized_replay: expected transitions of one step (no memory), got "
                f"sequence_length {sequence_length}"
            )
        scaled = self._synced_priorities() ** self.alpha
        probabilities = scaled / scaled.sum()
        cumulative = np.cumsum(probabilities)
        draws = np.random.random(batch_size) * cumulative[-1]
        indices = np.minimum(np.searchsorted(cumulative, draws, side="right"), len(scaled) - 1)
        count = len(scaled)
        largest_weight = (count * probabilities.min()) ** -self.beta
        weights = (count * probabilities[indices]) ** -self.beta / largest_weight
        return self._gather(
            indices, PrioritizedMiniBatch(indices, weights.astype(np.float32), self)
        )

    def update_priorities(self, indices: np.ndarray, td_errors: np.ndarray) -> None:
        """Sets the priorities of `indices` to |td_errors| + epsilon."""
        priorities = np.abs(np.asarray(td_errors, dtype=np.float64)) + self.epsilon
        self._synced_priorities()[indices] = priorities
        self._max_priority = max(self._max_priority, float(priorities.max()))

    def truncate(self, max_length: int, sequence_length: int = 1) -> None:
        """Drops the oldest rows, and their priorities, beyond `max_length`."""
        priorities = self._synced_priorities()
        super().truncate(max_length, sequence_length)
        self._priorities = priorities[len(priorities) - self.num_experiences :]

    def reset_agent(self) -> None:
        """Empties the buffer and its priorities."""
        super().reset_agent()
        self._forget_priorities()

    def load_from_file(self, file_object: BinaryIO) -> None:
        """Loads a saved buffer; its rows start with equal priorities."""
        super().load_from_file(file_object)
        self._forget_priorities()

    def _forget_priorities(self) -> None:
        self._priorities = np.zeros(0)
        self._max_priority = 1.0
