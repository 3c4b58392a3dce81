"""read_run_resources: a run's pace and peak memory from the scalars its trainer wrote."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from torch.utils.tensorboard import SummaryWriter

from mlagents_modelreg.research.curves import RETURN_TAG
from mlagents_modelreg.research.run_resources import (
    RunResources,
    buffer_init_steps_of,
    overall_steps_per_second,
    read_run_resources,
    run_cost,
)
from mlagents_modelreg.trainers.resources import PEAK_MEMORY_TAG, STEPS_PER_SECOND_TAG


def _write(folder: Path, points: list[tuple[int, float, float]]) -> None:
    """One event file: (step, pace, peak memory) per summary, beside a return."""
    writer = SummaryWriter(str(folder))
    for step, pace, peak in points:
        writer.add_scalar(RETURN_TAG, 1.0, step)
        writer.add_scalar(STEPS_PER_SECOND_TAG, pace, step)
        writer.add_scalar(PEAK_MEMORY_TAG, peak, step)
    writer.close()
    time.sleep(1.05)  # the next file gets a later name


def test_pace_over_the_run_weighs_each_summary_by_its_seconds() -> None:
    # 1000 steps at 100/s (10 s) then 1000 at 10/s (100 s): 2000 steps in 110 s.
    assert overall_steps_per_second((1000, 2000), (100.0, 10.0)) == pytest.approx(2000 / 110)


def test_pace_leaves_out_summaries_without_a_positive_pace() -> None:
    assert overall_steps_per_second((1000, 2000, 3000), (50.0, 0.0, 50.0)) == pytest.approx(50.0)
    assert overall_steps_per_second((1000,), (0.0,)) is None
    assert overall_steps_per_second((), ()) is None


def test_pace_once_updates_run_leaves_out_the_summaries_that_start_before() -> None:
    steps, rates = (1000, 2000, 3000, 4000), (200.0, 150.0, 20.0, 30.0)
    # Updates from step 1500: the summary at 2000 began at 1000, before them.
    assert overall_steps_per_second(steps, rates, from_step=1500) == pytest.approx(
        2000 / (1000 / 20 + 1000 / 30)
    )
    assert overall_steps_per_second(steps, rates, from_step=2000) == pytest.approx(
        2000 / (1000 / 20 + 1000 / 30)
    )
    assert overall_steps_per_second(steps, rates, from_step=5000) is None


def test_buffer_init_steps_are_read_from_a_runs_configuration() -> None:
    configuration = {"behaviors": {"Hopper": {"hyperparameters": {"buffer_init_steps": 10000}}}}
    assert buffer_init_steps_of(configuration, "Hopper") == 10000
    assert buffer_init_steps_of(configuration, "Walker2d") is None
    configuration["behaviors"]["Hopper"]["hyperparameters"]["buffer_init_steps"] = 0
    assert buffer_init_steps_of(configuration, "Hopper") is None
    assert (
        buffer_init_steps_of({"behaviors": {"Hopper": {"hyperparameters": {}}}}, "Hopper") is None
    )
    assert buffer_init_steps_of({}, "Hopper") is None


def test_a_run_and_its_resumption_give_one_pace_and_the_larger_peak(tmp_path: Path) -> None:
    _write(tmp_path, [(1000, 20.0, 900.0), (2000, 20.0, 1500.0)])
    _write(tmp_path, [(3000, 40.0, 1200.0), (4000, 40.0, 1300.0)])
    resources = read_run_resources(str(tmp_path))
    assert resources == RunResources(
        steps_per_second=pytest.approx(4000 / (50 + 50 + 25 + 25)),  # type: ignore[arg-type]
        peak_memory_mib=1500.0,
        last_step=4000,
    )
    assert resources.describe() == "26.7 steps/s, peak memory 1.46 GiB (up to step 4000)"
    updating = read_run_resources(str(tmp_path), updates_from=2000)
    assert updating is not None and updating.updating_steps_per_second == pytest.approx(40.0)
    assert updating.describe() == (
        "26.7 steps/s (40.0 once updates run), peak memory 1.46 GiB (up to step 4000)"
    )


def test_a_run_without_resource_scalars_has_none(tmp_path: Path) -> None:
    writer = SummaryWriter(str(tmp_path))
    writer.add_scalar(RETURN_TAG, 1.0, 1000)
    writer.close()
    assert read_run_resources(str(tmp_path)) is None
    assert read_run_resources(str(tmp_path / "missing")) is None


def test_the_peak_of_a_process_killed_after_its_checkpoint_still_counts(tmp_path: Path) -> None:
    # Killed at 3000, resumed from its checkpoint at 2000: the curves take the second file
    # from 2000 on, the peak takes every file.
    _write(tmp_path, [(1000, 20.0, 900.0), (2000, 20.0, 1000.0), (3000, 20.0, 2500.0)])
    _write(tmp_path, [(3000, 40.0, 1100.0), (4000, 40.0, 1200.0)])
    resources = read_run_resources(str(tmp_path))
    assert resources is not None and resources.peak_memory_mib == 2500.0


def test_a_config_without_steps_before_updates_gives_one_pace(tmp_path: Path) -> None:
    behavior = tmp_path / "run" / "Env"
    _write(behavior, [(1000, 20.0, 900.0), (2000, 40.0, 900.0)])
    (tmp_path / "run" / "configuration.yaml").write_text(
        "behaviors:\n  Env:\n    hyperparameters:\n      buffer_init_steps: 0\n"
    )
    resources = run_cost(behavior)
    assert resources is not None and resources.updating_steps_per_second is None
    assert resources.describe().startswith("26.7 steps/s, peak memory")
    (tmp_path / "run" / "configuration.yaml").write_text(
        "behaviors:\n  Env:\n    hyperparameters:\n      buffer_init_steps: 1000\n"
    )
    resources = run_cost(behavior)
    assert resources is not None and resources.updating_steps_per_second == pytest.approx(40.0)
