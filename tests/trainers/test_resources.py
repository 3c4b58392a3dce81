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


def test_samples_once_per_interval_and_the_pace_covers_it() -> None:
    clock, memory = FakeClock(), [100 * MIB]
    meter = _meter(clock, memory)
    meter.sample(0)
    clock.now += 4.0
    assert meter.sample(80) is None
    clock.now += 6.0
    sample = meter.sample(250)
    assert sample is not None
    assert sample.steps_per_second == pytest.approx(25.0)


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


def test_a_due_sample_soon_after_another_gives_memory_but_no_pace() -> None:
    clock, memory = FakeClock(), [100 * MIB]
    meter = _meter(clock, memory)
    meter.sample(0)
    clock.now += 0.2
    early = meter.sample(5, due=True)
    assert early is not None and early.steps_per_second is None
    clock.now += 10.0
    later = meter.sample(102)
    # The pace runs from the sample that last gave one (step 0), not the early one.
    assert later is not None and later.steps_per_second == pytest.approx(102 / 10.2)


def test_a_due_sample_within_the_interval_is_taken() -> None:
    clock, memory = FakeClock(), [100 * MIB]
    meter = _meter(clock, memory)
    meter.sample(0)
    clock.now += 2.0
    sample = meter.sample(40, due=True)
    assert sample is not None and sample.steps_per_second == pytest.approx(20.0)


@pytest.mark.parametrize("interval_s", [0.0, -1.0, float("nan")])
def test_bad_interval_is_refused(interval_s: float) -> None:
    with pytest.raises(ValueError, match="interval_s: expected a number > 0, got"):
        ResourceMeter(interval_s=interval_s)


def test_tree_memory_counts_a_child_process() -> None:
    size = 200 * MIB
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
    assert process_tree_rss_bytes() < own + size / 2
