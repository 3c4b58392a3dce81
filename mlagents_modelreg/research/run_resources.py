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
    """

    steps_per_second: float
    peak_memory_mib: float
    last_step: int

    def describe(self) -> str:
        """One line, e.g. '31.2 steps/s, peak memory 3.1 GiB (up to step 200000)'."""
        return (
            f"{self.steps_per_second:.1f} steps/s, peak memory {self.peak_memory_mib / 1024:.2f} "
            f"GiB (up to step {self.last_step})"
        )


def overall_steps_per_second(steps: tuple[int, ...], rates: tuple[float, ...]) -> float:
    """Steps over seconds of a pace curve: each rate covers the steps since the point before.

    The first point covers the steps from 0. Points with a pace of 0 or less are left out.

    Raises:
        ValueError: No point with a positive pace.
    """
    covered = seconds = 0.0
    previous = 0
    for step, rate in zip(steps, rates, strict=True):
        span = step - previous
        previous = step
        if rate > 0 and span > 0:
            covered += span
            seconds += span / rate
    if seconds <= 0:
        raise ValueError(f"expected a pace curve with a positive pace, got {list(rates)}")
    return covered / seconds


def read_run_resources(behavior_dir: str) -> Optional[RunResources]:
    """The cost of the run whose behaviour folder is `behavior_dir`.

    Returns:
        None for a run that recorded none (trained before this was recorded, by a stock
        trainer, or not yet at its second summary).
    """
    pace = read_curve(behavior_dir, STEPS_PER_SECOND_TAG)
    peak = read_curve(behavior_dir, PEAK_MEMORY_TAG)
    if not pace.values or not peak.values or max(pace.values) <= 0:
        return None
    return RunResources(
        steps_per_second=overall_steps_per_second(pace.steps, pace.values),
        peak_memory_mib=max(peak.values),
        last_step=max(pace.steps[-1], peak.steps[-1]),
    )
