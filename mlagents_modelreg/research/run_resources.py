"""What a finished (or running) run cost, read back from its TensorBoard scalars.

The trainers record memory and pace as they train (mlagents_modelreg.trainers.resources); this
module sums them up per run, for `inspect` and for the grid's console line of a finished run.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import yaml

from mlagents_modelreg.research.curves import (
    curve_from_event_files,
    largest_value,
    read_event_files,
)
from mlagents_modelreg.trainers.resources import PEAK_MEMORY_TAG, STEPS_PER_SECOND_TAG


@dataclass(frozen=True)
class RunResources:
    """A run's cost.

    The pace covers the time from each process's first trainer step to its last summary: not
    the environment's start, a time-aligned run's pre-training before its first step, or the
    final save and export.

    Attributes:
        steps_per_second: Steps over training seconds, over the summaries that recorded a
            pace (each summary's pace stands for the steps since the summary before).
        peak_memory_mib: The largest resident memory of the trainer and its child processes
            (the environment) sampled in any of the run's processes (a resumed run has one
            per resumption; samples every 10 s and at each summary, so a brief spike between
            two is missed).
        last_step: The last summary's step.
        updating_steps_per_second: The same over the summaries that start at or after the
            step the updates start at (buffer_init_steps > 0), None if none does or there is
            no such step: what the rest of a run costs once its first steps without updates
            are done (a run resumed without its replay buffer waits buffer_init_steps again,
            which this does not leave out).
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
        updates_from: The step its updates start at (hyperparameters.buffer_init_steps, when
            above 0), for :attr:`RunResources.updating_steps_per_second`.

    Returns:
        None for a run that recorded none (trained before this was recorded, by a stock
        trainer, or not yet at a summary with a pace).
    """
    files = read_event_files(behavior_dir)
    pace = curve_from_event_files(files, STEPS_PER_SECOND_TAG)
    overall = overall_steps_per_second(pace.steps, pace.values)
    peak = largest_value(files, PEAK_MEMORY_TAG)
    if overall is None or peak is None:
        return None
    updating = None
    if updates_from is not None and updates_from > 0:
        updating = overall_steps_per_second(pace.steps, pace.values, from_step=updates_from)
    return RunResources(
        steps_per_second=overall,
        peak_memory_mib=peak,
        last_step=pace.steps[-1],
        updating_steps_per_second=updating,
    )


def buffer_init_steps_of(configuration: dict[str, Any], behavior: str) -> Optional[int]:
    """hyperparameters.buffer_init_steps of `behavior` in a run's configuration, if above 0."""
    behaviors = configuration.get("behaviors") or {}
    hyperparameters = (behaviors.get(behavior) or {}).get("hyperparameters") or {}
    value = hyperparameters.get("buffer_init_steps")
    if isinstance(value, int) and not isinstance(value, bool) and value > 0:
        return value
    return None


def run_cost(
    behavior_dir: Path, configuration: Optional[dict[str, Any]] = None
) -> Optional[RunResources]:
    """:func:`read_run_resources` of a run's behaviour folder, with its buffer_init_steps.

    Args:
        behavior_dir: ``results/<run id>/<behaviour>``.
        configuration: The run's configuration; default: its ``configuration.yaml``, if any.
    """
    if configuration is None:
        path = behavior_dir.parent / "configuration.yaml"
        configuration = (yaml.safe_load(path.read_text()) or {}) if path.is_file() else {}
    updates_from = buffer_init_steps_of(configuration, behavior_dir.name)
    return read_run_resources(str(behavior_dir), updates_from=updates_from)
