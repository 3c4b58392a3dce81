"""What a finished (or running) run cost, read back from its TensorBoard scalars.

The trainers record memory and pace as they train (mlagents_modelreg.trainers.resources); this
module sums them up per run: for `inspect`, for the grid's console line of a finished run, and
for the results' tables.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from mlagents_modelreg.research.curves import read_curve
from mlagents_modelreg.trainers.resources import PEAK_MEMORY_TAG, STEPS_PER_SECOND_TAG


@dataclass(frozen=True)
class RunResources:
    """A run's cost.

    Attributes:
        steps_per_second: Steps over training seconds, over the summaries that recorded a
            pace (each summary's mean pace stands for the steps since the summary before).
        peak_memory_mib: The largest resident memory of the trainer and its child processes
            (the environment) sampled in any of the run's processes (a resumed run has one
            per resumption).
        last_step: The last summary's step.
        updating_steps_per_second: The same over the summaries that start at or after the
            step the updates start at (buffer_init_steps), None if none does or it was not
            given: what the rest of a run costs once its first steps without updates are done.
    """

    steps_per_second: float
    peak_memory_mib: float
    last_step: int
    updating_steps_per_second: Optional[float] = None

    def describe(self) -> str:
        """One line, e.g. '31.2 steps/s (28.9 once updates run), peak memory 3.10 GiB (...)'."""
        updating = (
            ""
            if self.updating_steps_per_second is None
            else f" ({self.updating_steps_per_second:.1f} once updates run)"
        )
        return (
            f"{self.steps_per_second:.1f} steps/s{updating}, peak memory "
            f"{self.peak_memory_mib / 1024:.2f} GiB (up to step {self.last_step})"
        )


def overall_steps_per_second(
    steps: tuple[int, ...], rates: tuple[float, ...], *, from_step: int = 0
) -> Optional[float]:
    """Steps over seconds of a pace curve: each rate covers the steps since the point before.

    The first point covers the steps from 0. Points with a pace of 0 or less are left out, and
    so are points whose span starts before `from_step`.

    Returns:
        None if no point is left.
    """
    covered = seconds = 0.0
    previous = 0
    for step, rate in zip(steps, rates, strict=True):
        span, span_start = step - previous, previous
        previous = step
        if rate > 0 and span > 0 and span_start >= from_step:
            covered += span
            seconds += span / rate
    return covered / seconds if seconds > 0 else None


def read_run_resources(
    behavior_dir: str, *, updates_from: Optional[int] = None
) -> Optional[RunResources]:
    """The cost of the run whose behaviour folder is `behavior_dir`.

    Args:
        behavior_dir: The behaviour's results folder.
        updates_from: The step its updates start at (hyperparameters.buffer_init_steps), for
            :attr:`RunResources.updating_steps_per_second`.

    Returns:
        None for a run that recorded none (trained before this was recorded, by a stock
        trainer, or not yet at a summary with a pace).
    """
    pace = read_curve(behavior_dir, STEPS_PER_SECOND_TAG)
    peak = read_curve(behavior_dir, PEAK_MEMORY_TAG)
    overall = overall_steps_per_second(pace.steps, pace.values)
    if overall is None or not peak.values:
        return None
    updating = None
    if updates_from is not None:
        updating = overall_steps_per_second(pace.steps, pace.values, from_step=updates_from)
    return RunResources(
        steps_per_second=overall,
        peak_memory_mib=max(peak.values),
        last_step=max(pace.steps[-1], peak.steps[-1]),
        updating_steps_per_second=updating,
    )


def buffer_init_steps_of(configuration: dict, behavior: str) -> Optional[int]:
    """hyperparameters.buffer_init_steps of `behavior` in a run's configuration.yaml, if set."""
    behaviors = configuration.get("behaviors") or {}
    hyperparameters = (behaviors.get(behavior) or {}).get("hyperparameters") or {}
    value = hyperparameters.get("buffer_init_steps")
    return value if isinstance(value, int) and not isinstance(value, bool) else None
