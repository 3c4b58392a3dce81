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


def _step(point: tuple[int, float]) -> int:
    return point[0]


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
    pieces: list[tuple[int, int, list[tuple[int, float]]]] = []
    for index, path in enumerate(
        sorted(glob.glob(os.path.join(behavior_dir, "events.out.tfevents.*")))
    ):
        accumulator = EventAccumulator(path, size_guidance={"scalars": 0})
        accumulator.Reload()
        tags = accumulator.Tags().get("scalars", [])
        if not tags:
            continue
        first_step = min(event.step for name in tags for event in accumulator.Scalars(name))
        values = (
            sorted(((e.step, float(e.value)) for e in accumulator.Scalars(tag)), key=_step)
            if tag in tags
            else []
        )
        pieces.append((first_step, index, values))
    history: list[tuple[int, float]] = []
    for first_step, _, values in sorted(pieces, key=lambda piece: (piece[0], piece[1])):
        history = [point for point in history if point[0] < first_step] + values
    return Curve(tuple(step for step, _ in history), tuple(value for _, value in history))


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
