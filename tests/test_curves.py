"""read_curve: one value per step from the event files of a run and its resumptions."""

from __future__ import annotations

import time
from pathlib import Path

from torch.utils.tensorboard import SummaryWriter

from mlagents_modelreg.curves import RETURN_TAG, read_curve


def _write(folder: Path, steps: range, value: float) -> None:
    """One event file, as one mlagents-learn process (a run or a resumption) writes it."""
    writer = SummaryWriter(str(folder))
    for step in steps:
        writer.add_scalar(RETURN_TAG, value, step)
    writer.close()
    time.sleep(1.05)  # the next file gets a later name and later wall times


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
