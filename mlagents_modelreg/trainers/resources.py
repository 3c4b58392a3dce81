"""What a training costs while it runs: memory of its processes and steps per second.

A trainer samples a :class:`ResourceMeter` as it advances (memory every ten seconds; memory and
pace just before each summary is written) and adds the samples to its stats
(TensorBoard scalars under ``Resources/``), so that every run, a plain mlagents-learn run
included, records what it took on the machine it ran on. Memory is the resident set of the
trainer's process and all its descendants (the environment build mlagents-learn started, and
its workers): the sum counts pages the processes share (libraries) once per process, so it
is an upper bound of what the run needs.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Optional

import psutil

#: The run's resident memory (trainer and its child processes), MiB, averaged per summary.
MEMORY_TAG = "Resources/Memory (MiB)"
#: The largest resident memory sampled since the trainer started (every 10 s and at each
#: summary: a brief spike between two samples is missed), MiB.
PEAK_MEMORY_TAG = "Resources/Peak memory (MiB)"
#: Trainer steps per second of wall time since the previous summary.
STEPS_PER_SECOND_TAG = "Resources/Steps per second"

#: Seconds between samples: listing a process tree costs about a millisecond.
SAMPLE_INTERVAL_S = 10.0

MIB = 2**20


def process_tree_rss_bytes(process: Optional[psutil.Process] = None) -> int:
    """Resident memory of `process` (default: this one) and all its descendants, in bytes.

    A child that ends while it is being read is left out.
    """
    root = process if process is not None else psutil.Process()
    total = root.memory_info().rss
    for child in root.children(recursive=True):
        try:
            total += child.memory_info().rss
        except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
            continue
    return total


@dataclass(frozen=True)
class ResourceSample:
    """One sample of a run's cost.

    Attributes:
        memory_mib: Resident memory of the process tree now.
        peak_memory_mib: The largest `memory_mib` sampled so far.
        steps_per_second: For a sample taken at a summary: the steps since the previous
            summary (or since the first sample) over the seconds since then; None otherwise.
    """

    memory_mib: float
    peak_memory_mib: float
    steps_per_second: Optional[float]


class ResourceMeter:
    """Samples memory at most once per interval, and memory and pace at each summary.

    The pace is measured from summary to summary, not from sample to sample: a trainer's step
    moves in jumps of whole trajectories (time_horizon steps), so rates over short samples
    would scatter, and their mean would weigh spans of unequal length alike.

    Args:
        interval_s: Seconds between memory samples; :meth:`sample` returns None in between.
        clock: Monotonic seconds.
        rss_bytes: Resident memory of what is measured, in bytes.
    """

    def __init__(
        self,
        *,
        interval_s: float = SAMPLE_INTERVAL_S,
        clock: Callable[[], float] = time.monotonic,
        rss_bytes: Callable[[], int] = process_tree_rss_bytes,
    ) -> None:
        if not interval_s > 0:
            raise ValueError(f"interval_s: expected a number > 0, got {interval_s!r}")
        self._interval_s = interval_s
        self._clock = clock
        self._rss_bytes = rss_bytes
        self._last_time: Optional[float] = None
        self._pace_from: Optional[tuple[float, int]] = None
        self._peak_mib = 0.0

    def sample(self, step: int, *, summary: bool = False) -> Optional[ResourceSample]:
        """A sample at trainer step `step`, or None if the last was less than an interval ago.

        Args:
            step: The trainer's step now.
            summary: The trainer is about to write a summary: sample whatever the interval,
                with the pace since the previous summary.
        """
        now = self._clock()
        if self._pace_from is None:
            self._pace_from = (now, step)
        if not summary and self._last_time is not None and now - self._last_time < self._interval_s:
            return None
        self._last_time = now
        memory_mib = self._rss_bytes() / MIB
        self._peak_mib = max(self._peak_mib, memory_mib)
        steps_per_second = None
        if summary:
            since, from_step = self._pace_from
            if now > since:
                steps_per_second = (step - from_step) / (now - since)
            self._pace_from = (now, step)
        return ResourceSample(memory_mib, self._peak_mib, steps_per_second)
