"""Learning curves from the TensorBoard event files that mlagents-learn writes."""

from __future__ import annotations

import glob
import os
import struct
from dataclasses import dataclass
from typing import Optional

from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
from tensorboard.compat.tensorflow_stub.pywrap_tensorflow import masked_crc32c

RETURN_TAG = "Environment/Cumulative Reward"


@dataclass(frozen=True)
class Curve:
    """One scalar over training steps.

    Attributes:
        steps: Training steps at which the scalar was written.
        values: The scalar's values.
    """

    steps: tuple[int, ...]
    values: tuple[float, ...]

    def mean(self) -> float:
        """Mean over all summaries (the 'mean return over training')."""
        return sum(self.values) / len(self.values) if self.values else float("nan")

    def last(self) -> float:
        """The last summary's value."""
        return self.values[-1] if self.values else float("nan")

    def value_at(self, step: int) -> float:
        """The value of the last summary written at or before `step`."""
        earlier = [v for s, v in zip(self.steps, self.values, strict=True) if s <= step]
        return earlier[-1] if earlier else float("nan")


@dataclass(frozen=True)
class EventFileScalars:
    """Every scalar one event file holds.

    Attributes:
        path: The event file.
        scalars: Per tag, its (step, value) points in the order of their steps.
    """

    path: str
    scalars: dict[str, tuple[tuple[int, float], ...]]

    def first_step(self) -> Optional[int]:
        """The first step of any scalar in the file, None if it holds none."""
        steps = [points[0][0] for points in self.scalars.values() if points]
        return min(steps) if steps else None


def _step(point: tuple[int, float]) -> int:
    return point[0]


def read_event_files(behavior_dir: str) -> list[EventFileScalars]:
    """Reads the scalars of every `events.out.tfevents.*` file of a folder, in name order.

    Read once and pass the result to :func:`curve_from_event_files` (and
    :func:`largest_value`) when several scalars of one run are wanted.
    """
    files: list[EventFileScalars] = []
    for path in sorted(glob.glob(os.path.join(behavior_dir, "events.out.tfevents.*"))):
        accumulator = EventAccumulator(path, size_guidance={"scalars": 0})
        accumulator.Reload()
        scalars = {
            tag: tuple(
                sorted(((e.step, float(e.value)) for e in accumulator.Scalars(tag)), key=_step)
            )
            for tag in accumulator.Tags().get("scalars", [])
        }
        files.append(EventFileScalars(path=path, scalars=scalars))
    return files


def curve_from_event_files(files: list[EventFileScalars], tag: str = RETURN_TAG) -> Curve:
    """One scalar's curve over a run's event files (see :func:`read_curve` for the order).

    Args:
        files: The run's event files, as :func:`read_event_files` returns them.
        tag: The scalar's TensorBoard tag.
    """
    pieces: list[tuple[int, int, tuple[tuple[int, float], ...]]] = []
    for index, scalars in enumerate(files):
        first_step = scalars.first_step()
        if first_step is None:
            continue
        pieces.append((first_step, index, scalars.scalars.get(tag, ())))
    history: list[tuple[int, float]] = []
    for first_step, _, values in sorted(pieces, key=lambda piece: (piece[0], piece[1])):
        history = [point for point in history if point[0] < first_step] + list(values)
    return Curve(tuple(step for step, _ in history), tuple(value for _, value in history))


def largest_value(files: list[EventFileScalars], tag: str) -> Optional[float]:
    """The largest value of scalar `tag` in any of the event files, None if none has it.

    Unlike :func:`curve_from_event_files`, nothing is replaced by a later file: a process
    killed after its last checkpoint still counts with all it wrote.
    """
    values = [value for scalars in files for _, value in scalars.scalars.get(tag, ())]
    return max(values) if values else None


def read_curve(behavior_dir: str, tag: str = RETURN_TAG) -> Curve:
    """Reads one scalar from `results/<run-id>/<behaviour>/events.out.tfevents.*`.

    Each mlagents-learn process (a run, each of its resumptions) writes its own event file.
    A run resumed after a stop that did not save (SIGKILL) goes on from its last checkpoint
    and writes again the steps after it; the files are therefore put in the order of the
    first step each holds (of any scalar, as a tag may be missing from a summary), and a
    file replaces what earlier files hold from its first step on. No clock is involved.

    Args:
        behavior_dir: The behaviour's results folder.
        tag: The scalar's TensorBoard tag.

    Returns:
        The curve, one value per step; empty if the run wrote no such scalar yet.
    """
    return curve_from_event_files(read_event_files(behavior_dir), tag)


@dataclass(frozen=True)
class EventFileProblem:
    """Why an event file could not be read whole.

    Attributes:
        reason: What is wrong, with the byte offset.
        cut_off: Only its last record is cut off (a process killed while writing it, or one
            still writing): the records before it are read, and no data was lost but the last.
    """

    reason: str
    cut_off: bool


def event_file_problem(path: str) -> Optional[EventFileProblem]:
    """Checks an event file's records (length, CRCs) as TensorBoard writes them.

    TensorBoard's reader stops at the first bad record without a word, so that a corrupt
    file silently loses every summary after it; this says so.

    Returns:
        None for a whole file; otherwise what is wrong and where.
    """
    try:
        with open(path, "rb") as file:
            data = file.read()
    except OSError as error:
        return EventFileProblem(f"cannot be read ({error.strerror or error})", cut_off=False)
    offset, size = 0, len(data)
    while offset < size:
        if size - offset < 12:
            return EventFileProblem(f"ends in a cut-off record at byte {offset} of {size}", True)
        header = data[offset : offset + 8]
        (length,) = struct.unpack("<Q", header)
        (header_crc,) = struct.unpack("<I", data[offset + 8 : offset + 12])
        if masked_crc32c(header) != header_crc:
            return EventFileProblem(
                f"corrupt: the record at byte {offset} of {size} fails its length check", False
            )
        end = offset + 12 + length + 4
        if end > size:
            return EventFileProblem(f"ends in a cut-off record at byte {offset} of {size}", True)
        record = data[offset + 12 : offset + 12 + length]
        (record_crc,) = struct.unpack("<I", data[end - 4 : end])
        if masked_crc32c(record) != record_crc:
            return EventFileProblem(
                f"corrupt: the record at byte {offset} of {size} fails its data check", False
            )
        offset = end
    return None
