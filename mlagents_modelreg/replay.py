"""A replay buffer that samples mini-batches with numpy instead of Python loops.

ML-Agents' `AgentBuffer.sample_mini_batch` gathers every sampled entry of every field in
Python; in an off-policy run on this project's stand-ins it takes more than half of the
training time (3DBallHard, batch 256: 390 s of 920 s). This buffer keeps a numpy copy of each
field, extended as the field grows at its end and rebuilt after a truncation, and gathers
with one fancy index per field. It is an AgentBuffer in every other respect (ML-Agents
appends to it, truncates it, saves and loads it as usual), and for the same numpy random
state it returns exactly the mini-batch that AgentBuffer would.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np
from mlagents.trainers.buffer import AgentBuffer, AgentBufferField


class _FieldMirror:
    """A numpy copy of one AgentBufferField, valid while the field only grows at its end."""

    def __init__(self) -> None:
        self._storage: Optional[np.ndarray] = None
        self._length = 0
        self._first: Any = None
        self._last: Any = None

    def _extends_mirrored(self, field: AgentBufferField) -> bool:
        # The mirror holds references to the entries it checks, so `is` cannot be fooled by
        # a reused id; ML-Agents only appends to, truncates or clears the update buffer.
        return (
            self._storage is not None
            and 0 < self._length <= len(field)
            and field[0] is self._first
            and field[self._length - 1] is self._last
        )

    def _append(self, rows: np.ndarray, length: int) -> bool:
        assert self._storage is not None
        if rows.shape[1:] != self._storage.shape[1:] or rows.dtype != self._storage.dtype:
            return False
        if length > len(self._storage):
            grown = np.empty((max(length, 2 * len(self._storage)), *rows.shape[1:]), rows.dtype)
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
        self._first, self._last = field[0], field[length - 1]
        assert self._storage is not None
        return self._storage[:length]


class MirroredAgentBuffer(AgentBuffer):
    """AgentBuffer whose sample_mini_batch gathers from numpy mirrors of its fields."""

    def __init__(self) -> None:
        super().__init__()
        self._mirrors: dict[Any, _FieldMirror] = {}

    def sample_mini_batch(self, batch_size: int, sequence_length: int = 1) -> AgentBuffer:
        """A uniformly sampled mini-batch, as AgentBuffer.sample_mini_batch returns it."""
        fields = list(self.items())
        if sequence_length != 1 or any(field.contains_lists for _, field in fields):
            return super().sample_mini_batch(batch_size, sequence_length)
        indices = np.random.randint(self.num_experiences, size=batch_size)
        mini_batch = AgentBuffer()
        for key, field in fields:
            if len(field) == 0:
                mini_batch[key].set([])
                continue
            mirror = self._mirrors.setdefault(key, _FieldMirror())
            mini_batch[key].set(list(mirror.array(field)[indices]))
        return mini_batch
