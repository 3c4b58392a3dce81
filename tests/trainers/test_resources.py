"""ResourceMeter and process_tree_rss_bytes: a run's memory and pace as it trains."""

from __future__ import annotations

import subprocess
import sys
import time

import psutil
import pytest

from mlagents_modelreg.trainers.resources import MIB, ResourceMeter, process_tree_rss_bytes


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def _meter(clock: FakeClock, memory: list[int], interval_s: float = 10.0) -> ResourceMeter:
    return ResourceMeter(interval_s=interval_s, clock=clock, rss_bytes=lambda: memory[0])


def test_first_sample_has_memory_and_no_pace() -> None:
    clock, memory = FakeClock(), [300 * MIB]
    sample = _meter(clock, memory).sample(0)
    assert sample is not None
    assert sample.memory_mib == 300.0
    assert sample.peak_memory_mib == 300.0
    assert sample.steps_per_second is None


def test_memory_is_sampled_once_per_interval_without_a_pace() -> None:
    clock, memory = FakeClock(), [100 * MIB]
    meter = _meter(clock, memory)
    meter.sample(0)
    clock.now += 4.0
    assert meter.sample(80) is None
    clock.now += 6.0
    sample = meter.sample(250)
    assert sample is not None and sample.steps_per_second is None


def test_the_pace_runs_from_summary_to_summary_whatever_was_sampled_between() -> None:
    clock, memory = FakeClock(), [100 * MIB]
    meter = _meter(clock, memory)
    meter.sample(0)  # the first sample: where the first summary's pace starts
    for step in (250, 250, 500):  # steps move in whole trajectories
        clock.now += 10.0
        meter.sample(step)
    clock.now += 2.0
    first = meter.sample(500, summary=True)  # within the interval: taken all the same
    assert first is not None and first.steps_per_second == pytest.approx(500 / 32.0)
    clock.now += 20.0
    second = meter.sample(1000, summary=True)
    assert second is not None and second.steps_per_second == pytest.approx(500 / 20.0)


def test_peak_is_the_largest_memory_sampled() -> None:
    clock, memory = FakeClock(), [100 * MIB]
    meter = _meter(clock, memory)
    meter.sample(0)
    for value, step in ((500, 10), (200, 20)):
        memory[0] = value * MIB
        clock.now += 10.0
        sample = meter.sample(step)
    assert sample is not None
    assert sample.memory_mib == 200.0
    assert sample.peak_memory_mib == 500.0


def test_a_summary_as_the_first_sample_has_no_pace() -> None:
    clock, memory = FakeClock(), [100 * MIB]
    sample = _meter(clock, memory).sample(700, summary=True)
    assert sample is not None and sample.steps_per_second is None


@pytest.mark.parametrize("interval_s", [0.0, -1.0, float("nan")])
def test_bad_interval_is_refused(interval_s: float) -> None:
    with pytest.raises(ValueError, match="interval_s: expected a number > 0, got"):
        ResourceMeter(interval_s=interval_s)


def test_tree_memory_counts_a_child_process() -> None:
    size = 200 * MIB
    before = process_tree_rss_bytes()
    child = subprocess.Popen(
        [
            sys.executable,
            "-c",
            f"import sys, time; b = bytearray({size}); b[::4096] = b'x' * len(b[::4096]); "
            "print('ready', flush=True); time.sleep(60)",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout is not None and child.stdout.readline().strip() == "ready"
        own = psutil.Process().memory_info().rss
        child_rss = psutil.Process(child.pid).memory_info().rss
        assert child_rss > size
        tree = process_tree_rss_bytes()
        # Both measured at slightly different times: allow this process's own noise.
        assert tree >= own + child_rss - 50 * MIB
    finally:
        child.kill()
        child.wait()
    time.sleep(0.05)
    assert process_tree_rss_bytes() < before + size / 2
