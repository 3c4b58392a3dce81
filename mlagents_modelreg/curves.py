"""Learning curves from the TensorBoard event files that mlagents-learn writes."""

from __future__ import annotations

import glob
import os
from dataclasses import dataclass

from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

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


def read_curve(behavior_dir: str, tag: str = RETURN_TAG) -> Curve:
    """Reads one scalar from `results/<run-id>/<behaviour>/events.out.tfevents.*`.

    Args:
        behavior_dir: The behaviour's results folder.
        tag: The scalar's TensorBoard tag.

    Returns:
        The curve, one value per step; empty if the run wrote no such scalar yet. Where a
        resumed run wrote steps again (after a stop without a save), its values are kept.
    """
    if not glob.glob(os.path.join(behavior_dir, "events.out.tfevents.*")):
        return Curve((), ())
    accumulator = EventAccumulator(behavior_dir, size_guidance={"scalars": 0})
    accumulator.Reload()
    if tag not in accumulator.Tags().get("scalars", []):
        return Curve((), ())
    history: list[tuple[int, float]] = []
    # In the order written: a run resumed after a stop that did not save (SIGKILL) writes
    # again the steps after its last checkpoint, in a new file; the steps it goes back over
    # are replaced, not kept twice (TensorBoard's own purge does not see across files).
    for event in sorted(accumulator.Scalars(tag), key=lambda event: event.wall_time):
        while history and history[-1][0] >= event.step:
            history.pop()
        history.append((event.step, float(event.value)))
    return Curve(tuple(step for step, _ in history), tuple(value for _, value in history))
