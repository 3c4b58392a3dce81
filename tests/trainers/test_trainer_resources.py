"""The trainers' mixin adds memory and pace to the stats, before ML-Agents writes a summary."""

from __future__ import annotations

import threading
from typing import Any

import pytest
from mlagents_envs.side_channel.stats_side_channel import StatsAggregationMethod

from mlagents_modelreg.trainers.resources import (
    MEMORY_TAG,
    MIB,
    PEAK_MEMORY_TAG,
    STEPS_PER_SECOND_TAG,
    ResourceMeter,
)
from mlagents_modelreg.trainers.trainer_mixin import ModelRegTrainerMixin

AVERAGE, MOST_RECENT = StatsAggregationMethod.AVERAGE, StatsAggregationMethod.MOST_RECENT


class FakeStats:
    def __init__(self, calls: list[tuple[Any, ...]]) -> None:
        self.calls = calls

    def add_stat(self, key: str, value: float, aggregation=AVERAGE) -> None:
        self.calls.append(("add", key, round(value, 6), aggregation))


class RLTrainerStandIn:
    """What the mixin calls of ML-Agents' RLTrainer."""

    calls: list[tuple[Any, ...]]

    def advance(self) -> None:
        self.calls.append(("advance",))

    def _write_summary(self, step: int) -> None:
        self.calls.append(("write", step))


class Trainer(ModelRegTrainerMixin, RLTrainerStandIn):
    def __init__(self, clock: list[float]) -> None:  # not the mixin's: no ML-Agents trainer
        self.calls = []
        self._stats_reporter = FakeStats(self.calls)  # type: ignore[assignment]
        self._resource_meter = ResourceMeter(clock=lambda: clock[0], rss_bytes=lambda: 300 * MIB)
        self._advancing = threading.RLock()
        self._step = 0


def test_memory_is_added_as_it_advances_and_the_pace_before_each_summary() -> None:
    clock = [0.0]
    trainer = Trainer(clock)
    trainer.advance()
    assert trainer.calls == [
        ("advance",),
        ("add", MEMORY_TAG, 300.0, AVERAGE),
        ("add", PEAK_MEMORY_TAG, 300.0, MOST_RECENT),
    ]
    trainer.calls.clear()
    clock[0], trainer._step = 4.0, 1000  # within the interval: no memory sample
    trainer.advance()
    assert trainer.calls == [("advance",)]
    trainer.calls.clear()
    trainer._write_summary(1000)
    assert trainer.calls == [
        ("add", MEMORY_TAG, 300.0, AVERAGE),
        ("add", PEAK_MEMORY_TAG, 300.0, MOST_RECENT),
        ("add", STEPS_PER_SECOND_TAG, pytest.approx(250.0), MOST_RECENT),
        ("write", 1000),
    ]
