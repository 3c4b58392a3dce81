"""read_curve: one value per step from the event files of a run and its resumptions."""

from __future__ import annotations

import time
from pathlib import Path

from torch.utils.tensorboard import SummaryWriter

from mlagents_modelreg.research.curves import (
    RETURN_TAG,
    curve_from_event_files,
    largest_value,
    read_curve,
    read_event_files,
)


def _write(
    folder: Path,
    steps: range,
    value: float,
    *,
    reward_from: int = 0,
    clock_offset: float = 0.0,
) -> None:
    """One event file, as one mlagents-learn process (a run or a resumption) writes it.

    A loss every summary; the return only from `reward_from` on (no episode ended before);
    wall times shifted by `clock_offset` seconds (a clock set back).
    """
    writer = SummaryWriter(str(folder))
    for step in steps:
        walltime = time.time() + clock_offset
        writer.add_scalar("Losses/Value Loss", 0.5, step, walltime=walltime)
        if step >= reward_from:
            writer.add_scalar(RETURN_TAG, value, step, walltime=walltime)
    writer.close()
    time.sleep(1.05)  # the next file gets a later name


def test_a_run_and_its_resumption_after_a_saved_stop_are_joined(tmp_path: Path) -> None:
    _write(tmp_path, range(1000, 21000, 1000), 1.0)
    _write(tmp_path, range(21000, 31000, 1000), 2.0)
    curve = read_curve(str(tmp_path))
    assert curve.steps == tuple(range(1000, 31000, 1000))
    assert curve.values == (1.0,) * 20 + (2.0,) * 10


def test_steps_written_again_after_a_kill_keep_the_resumed_values_once(tmp_path: Path) -> None:
    _write(tmp_path, range(1000, 36000, 1000), 1.0)  # killed at 35000
    _write(tmp_path, range(21000, 41000, 1000), 2.0)  # resumed from the checkpoint at 20000
    curve = read_curve(str(tmp_path))
    assert curve.steps == tuple(range(1000, 41000, 1000))
    assert curve.values == (1.0,) * 20 + (2.0,) * 20
    assert curve.value_at(30000) == 2.0


def test_a_folder_without_events_gives_an_empty_curve(tmp_path: Path) -> None:
    assert read_curve(str(tmp_path)).steps == ()


def test_a_return_missing_from_the_first_summaries_after_a_kill_leaves_no_stale_value(
    tmp_path: Path,
) -> None:
    _write(tmp_path, range(1000, 36000, 1000), 1.0)  # killed at 35000
    _write(tmp_path, range(21000, 41000, 1000), 2.0, reward_from=23000)  # long first episode
    curve = read_curve(str(tmp_path))
    assert curve.steps == (*range(1000, 21000, 1000), *range(23000, 41000, 1000))
    assert curve.value_at(22000) == 1.0  # the last value written before, at 20000


def test_a_clock_set_back_changes_nothing(tmp_path: Path) -> None:
    _write(tmp_path, range(1000, 21000, 1000), 1.0)
    _write(tmp_path, range(21000, 31000, 1000), 2.0, clock_offset=-3600.0)  # saved stop
    curve = read_curve(str(tmp_path))
    assert curve.steps == tuple(range(1000, 31000, 1000))
    assert curve.values == (1.0,) * 20 + (2.0,) * 10


def test_one_read_of_the_event_files_gives_every_scalar_as_read_curve_does(
    tmp_path: Path,
) -> None:
    _write(tmp_path, range(1000, 36000, 1000), 1.0)  # killed at 35000
    _write(tmp_path, range(21000, 41000, 1000), 2.0, reward_from=23000)
    files = read_event_files(str(tmp_path))
    assert len(files) == 2 and files[1].first_step() == 21000
    for tag in (RETURN_TAG, "Losses/Value Loss", "Missing/Tag"):
        assert curve_from_event_files(files, tag) == read_curve(str(tmp_path), tag)
    assert largest_value(files, RETURN_TAG) == 2.0
    assert largest_value(files, "Missing/Tag") is None
    assert read_event_files(str(tmp_path / "missing")) == []
