"""Observation fields of the replay buffer, each held once and in the smallest exact dtype.

ML-Agents keeps a replay buffer's fields as Python lists of float32 arrays, an observation
twice (as the observation of its step and as the next observation of the step before), and a
numpy-sampling buffer adds a contiguous copy of each. For a 9x84x84 camera that is about
760 KiB per transition where its uint8 frames are 63.5 KiB. Here:

- :class:`ObservationField` keeps an observation field in one preallocated ring of rows that
  grows (doubling) up to the buffer's size, encoded by the narrowest :class:`Codec` that gives
  every row back bit for bit: uint8 or int16 holding k for values k / 255 (camera frames and
  their differences), else float32. Every row is checked when it is stored; a row that does
  not fit widens the field, never rounds.
- :class:`NextObservationField` stores a next observation by reference to the observation
  row after it when the two are equal (checked value by value, so the reference is exact even
  across agents), and keeps its own copy only where they differ: the last step of a
  trajectory piece, or a terminal observation.

Both are AgentBufferFields to ML-Agents (len, indexing, extend, append, set, reset_field), so
ML-Agents' trainer appends, truncates, saves and loads as before; MirroredAgentBuffer samples
them with :meth:`ObservationField.gather`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from mlagents.trainers.buffer import AgentBufferField

_DENOMINATOR = np.float32(255.0)


@dataclass(frozen=True)
class Codec:
    """How rows are stored: float32 as is, or integers k for the values k / 255.

    Attributes:
        dtype: Storage dtype.
    """

    dtype: np.dtype

    @property
    def exact_integers(self) -> bool:
        """Whether rows are stored as integers k (values k / 255)."""
        return self.dtype.kind == "i" or self.dtype.kind == "u"

    def encode(self, rows: np.ndarray) -> Optional[np.ndarray]:
        """The rows in this codec's dtype, or None where some value would not come back exact."""
        rows = np.asarray(rows, dtype=np.float32)
        if not self.exact_integers:
            return rows
        info = np.iinfo(self.dtype)
        scaled = np.rint(rows * _DENOMINATOR)
        if scaled.size and (scaled.min() < info.min or scaled.max() > info.max):
            return None
        encoded = scaled.astype(self.dtype)
        if not np.array_equal(self.decode(encoded).view(np.uint32), rows.view(np.uint32)):
            return None  # bit for bit: -0.0 and the like stay float32
        return encoded

    def decode(self, stored: np.ndarray) -> np.ndarray:
        """Float32 rows from stored rows (k / 255 computed in float32, as ML-Agents decodes)."""
        if not self.exact_integers:
            return stored
        return stored.astype(np.float32) / _DENOMINATOR


CODECS = (Codec(np.dtype(np.uint8)), Codec(np.dtype(np.int16)), Codec(np.dtype(np.float32)))
"""Narrowest first: a field starts with the first that holds its rows and widens when needed."""


def smallest_exact_encoding(rows: np.ndarray, start: int = 0) -> tuple[int, np.ndarray]:
    """The first codec from CODECS[start] on that holds the rows exactly: its index, the rows."""
    for index in range(start, len(CODECS)):
        encoded = CODECS[index].encode(rows)
        if encoded is not None:
            return index, encoded
    raise AssertionError("float32 holds every float32 row")


_CHUNK_BYTES = 16 * 2**20  # rows are allocated in chunks of about this size


class _Ring:
    """Rows with global indices [start, end), in fixed-size chunks allocated as rows arrive.

    Chunks are never copied to grow, so memory follows the rows kept (no doubling peaks), and
    a chunk whose rows have all been dropped is freed. Global index g lives in chunk
    g // chunk_rows at row g % chunk_rows.
    """

    def __init__(self, row_shape: tuple[int, ...], dtype: np.dtype, capacity_limit: int) -> None:
        self.row_shape = row_shape
        self.dtype = np.dtype(dtype)
        self.chunk_rows = self._rows_per_chunk(capacity_limit)
        self.chunks: dict[int, np.ndarray] = {}
        self.start = 0
        self.end = 0

    def _rows_per_chunk(self, limit: int) -> int:
        row_bytes = max(1, int(np.prod(self.row_shape, dtype=np.int64)) * self.dtype.itemsize)
        return int(max(1, min(max(1, limit), _CHUNK_BYTES // row_bytes)))

    @property
    def itemsize(self) -> int:
        """Bytes per stored value."""
        return self.dtype.itemsize

    @property
    def allocated_bytes(self) -> int:
        """Bytes of the chunks held."""
        return sum(chunk.nbytes for chunk in self.chunks.values())

    def __len__(self) -> int:
        return self.end - self.start

    def append(self, rows: np.ndarray) -> None:
        position = 0
        while position < len(rows):
            g = self.end + position
            number, offset = divmod(g, self.chunk_rows)
            chunk = self.chunks.get(number)
            if chunk is None:
                chunk = self.chunks[number] = np.empty(
                    (self.chunk_rows, *self.row_shape), self.dtype
                )
            count = min(len(rows) - position, self.chunk_rows - offset)
            chunk[offset : offset + count] = rows[position : position + count]
            position += count
        self.end += len(rows)

    def take(self, positions: np.ndarray) -> np.ndarray:
        """Rows at positions counted from the oldest row kept."""
        indices = self.start + np.asarray(positions, dtype=np.int64)
        numbers, offsets = np.divmod(indices, self.chunk_rows)
        first = int(numbers.min()) if len(numbers) else 0
        if len(numbers) and int(numbers.max()) == first:
            return self.chunks[first][offsets]
        out = np.empty((len(indices), *self.row_shape), self.dtype)
        for number in np.unique(numbers).tolist():
            where = numbers == number
            out[where] = self.chunks[number][offsets[where]]
        return out

    def drop_oldest(self, count: int) -> None:
        self.start += min(count, len(self))
        for number in [n for n in self.chunks if (n + 1) * self.chunk_rows <= self.start]:
            del self.chunks[number]

    def astype(self, dtype: np.dtype, convert: Callable[[np.ndarray], np.ndarray]) -> None:
        """Re-stores the kept rows in another dtype, converted by `convert`."""
        empty = np.empty((0, *self.row_shape), self.dtype)
        kept = self.take(np.arange(len(self))) if len(self) else empty
        self.dtype = np.dtype(dtype)
        self.chunk_rows = self._rows_per_chunk(self.chunk_rows)
        self.chunks = {}
        self.end = self.start
        if len(kept):
            self.append(convert(kept))


class ObservationField(AgentBufferField):
    """An AgentBufferField of one observation, stored in a ring of compact rows.

    Behaves as ML-Agents' list of float32 arrays for what ML-Agents does with an update buffer:
    len, indexing (a float32 array, or a list of them for a slice), iteration, extend,
    append, set, reset_field; numpy reads it whole through ``__array__``.
    """

    def __init__(self, capacity: int) -> None:
        """An empty field that preallocates up to `capacity` rows as it grows."""
        super().__init__()
        self._capacity = capacity
        self._ring: Optional[_Ring] = None
        self._codec_index = 0
        self._listeners: list[NextObservationField] = []

    # --- what the replay buffer uses ----------------------------------------------------

    @property
    def codec(self) -> Codec:
        """The codec rows are stored with now."""
        return CODECS[self._codec_index]

    def _widened(self, previous: Codec, stored: np.ndarray) -> np.ndarray:
        rows = self.codec.encode(previous.decode(stored))
        if rows is None:  # CODECS run from narrow to wide: a later one holds every value
            raise AssertionError(f"{self.codec.dtype} cannot hold rows stored as {previous.dtype}")
        return rows

    @property
    def row_bytes(self) -> int:
        """Bytes per stored row (0 before the first row)."""
        if self._ring is None:
            return 0
        return int(np.prod(self._ring.row_shape, dtype=np.int64)) * self._ring.itemsize

    @property
    def global_end(self) -> int:
        """Global index one past the newest row (rows keep their index as older ones go)."""
        return 0 if self._ring is None else self._ring.end

    @property
    def global_start(self) -> int:
        """Global index of the oldest row kept."""
        return 0 if self._ring is None else self._ring.start

    def gather(self, positions: np.ndarray) -> np.ndarray:
        """Float32 rows at positions counted from the oldest row kept."""
        assert self._ring is not None
        return self.codec.decode(self._ring.take(np.asarray(positions, dtype=np.int64)))

    def rows_at_global(self, indices: np.ndarray) -> np.ndarray:
        """Float32 rows at global indices (which must be kept)."""
        assert self._ring is not None
        return self.gather(np.asarray(indices, dtype=np.int64) - self._ring.start)

    def drop_oldest(self, count: int) -> None:
        """Forgets the `count` oldest rows (ML-Agents' truncate)."""
        if self._ring is not None:
            self._ring.drop_oldest(count)

    def add_listener(self, field: NextObservationField) -> None:
        """A next-observation field to tell about new rows (it may refer to them)."""
        self._listeners.append(field)

    def extend_rows(self, rows: np.ndarray) -> None:
        """Appends float32 rows (n, *shape), each stored exactly."""
        if len(rows) == 0:
            return
        index, encoded = smallest_exact_encoding(rows, self._codec_index)
        if self._ring is None:
            self._ring = _Ring(rows.shape[1:], encoded.dtype, self._capacity)
        elif rows.shape[1:] != self._ring.row_shape:
            raise ValueError(
                f"observation rows of shape {rows.shape[1:]} in a field of {self._ring.row_shape}"
            )
        if index != self._codec_index:
            previous = self.codec
            self._codec_index = index
            self._ring.astype(encoded.dtype, lambda old: self._widened(previous, old))
        first = self._ring.end
        self._ring.append(encoded)
        for listener in self._listeners:
            listener.observations_added(first, rows)

    # --- AgentBufferField's interface ---------------------------------------------------

    def __len__(self) -> int:
        return 0 if self._ring is None else len(self._ring)

    def __bool__(self) -> bool:
        return len(self) > 0

    def __getitem__(self, index: Any) -> Any:
        if isinstance(index, slice):
            return list(self.gather(np.arange(*index.indices(len(self)))))
        position = index + len(self) if index < 0 else index
        if not 0 <= position < len(self):
            raise IndexError("replay field index out of range")
        return self.gather(np.array([position]))[0]

    def __iter__(self) -> Iterator[np.ndarray]:
        for position in range(len(self)):
            yield self.gather(np.array([position]))[0]

    def __array__(self, dtype: Any = None) -> np.ndarray:
        whole = self.gather(np.arange(len(self))) if len(self) else np.zeros(0, np.float32)
        return whole if dtype is None else whole.astype(dtype)

    @property
    def contains_lists(self) -> bool:
        """Never: an observation row is an array."""
        return False

    def append(self, element: Any, padding_value: float = 0.0) -> None:
        """Appends one row (ML-Agents' append)."""
        self.padding_value = padding_value
        self.extend_rows(np.asarray(element, dtype=np.float32)[None])

    def extend(self, data: Sequence[Any]) -> None:  # type: ignore[override]
        """Appends rows (ML-Agents' extend: a list of arrays, or an array of rows)."""
        if len(data):
            self.extend_rows(np.asarray(data, dtype=np.float32))

    def set(self, data: Sequence[Any]) -> None:
        """Replaces the rows."""
        self.reset_field()
        self.extend(data)

    def reset_field(self) -> None:
        """Forgets every row."""
        self._ring = None
        self._codec_index = 0
        for listener in self._listeners:
            listener.reset_field()

    def __setitem__(self, index: Any, value: Any) -> None:
        raise TypeError("replay observation fields are appended to and truncated, not edited")


class NextObservationField(ObservationField):
    """Next observations that refer to the observation row after them where the two are equal.

    Row g refers to observation row g + 1 once that row exists and equals it; until then, or
    where they differ, the row keeps its own float32 copy.
    """

    def __init__(self, capacity: int, observations: ObservationField) -> None:
        """An empty field paired with the observation field of the same sensor."""
        super().__init__(capacity)
        self._observations = observations
        observations.add_listener(self)
        self._own: dict[int, np.ndarray] = {}
        self._start = 0
        self._end = 0

    @property
    def own_rows(self) -> int:
        """How many rows keep their own copy."""
        return len(self._own)

    @property
    def row_bytes(self) -> int:
        """Bytes per row kept as its own copy (0 before the first row)."""
        own = next(iter(self._own.values()), None)
        return 0 if own is None else own.nbytes

    def _refer_where_equal(self, first: int, stop: int) -> None:
        """Drops own copies of rows first..stop-1 whose next observation row equals them."""
        candidates = [g for g in range(first, stop) if g in self._own]
        linkable = [
            g
            for g in candidates
            if self._observations.global_start <= g + 1 < self._observations.global_end
        ]
        if not linkable:
            return
        following = self._observations.rows_at_global(np.array(linkable) + 1)
        for g, row in zip(linkable, following, strict=True):
            if np.array_equal(row.view(np.uint32), self._own[g].view(np.uint32)):
                del self._own[g]

    def observations_added(self, first: int, rows: np.ndarray) -> None:
        """The paired field stored rows from global index `first`: link to them."""
        del rows
        self._refer_where_equal(first - 1, self._end)

    def extend_rows(self, rows: np.ndarray) -> None:
        """Appends float32 next-observation rows, referring where the following row equals."""
        first = self._end
        for offset, row in enumerate(np.asarray(rows, dtype=np.float32)):
            self._own[first + offset] = np.array(row)
        self._end += len(rows)
        self._refer_where_equal(first, self._end)

    def gather(self, positions: np.ndarray) -> np.ndarray:
        """Float32 rows at positions counted from the oldest row kept."""
        indices = self._start + np.asarray(positions, dtype=np.int64)
        own = np.array([g in self._own for g in indices.tolist()], dtype=bool)
        if not own.any():
            return self._observations.rows_at_global(indices + 1)
        first = self._own[int(indices[own][0])]
        out = np.empty((len(indices), *first.shape), np.float32)
        if (~own).any():
            out[~own] = self._observations.rows_at_global(indices[~own] + 1)
        out[own] = np.stack([self._own[g] for g in indices[own].tolist()])
        return out

    def drop_oldest(self, count: int) -> None:
        """Forgets the `count` oldest rows."""
        stop = self._start + min(count, len(self))
        for g in [g for g in self._own if g < stop]:
            del self._own[g]
        self._start = stop

    def __len__(self) -> int:
        return self._end - self._start

    def reset_field(self) -> None:
        """Forgets every row."""
        self._own.clear()
        self._start = self._end = self._observations.global_end
