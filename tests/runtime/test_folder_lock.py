"""folder_lock: one process per run or grid folder; a dead holder's lock is taken over."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mlagents_modelreg.runtime.folder_lock import (
    RUN_LOCK,
    FolderHeldError,
    acquire,
    live_holder,
    read_holder,
)

_HOLD = """
import sys, time
from pathlib import Path
from mlagents_modelreg.runtime.folder_lock import acquire
acquire(Path(sys.argv[1]), sys.argv[2], warn=print)
print("held", flush=True)
time.sleep(600)
"""


def _holder_process(folder: Path, name: str = RUN_LOCK) -> subprocess.Popen:
    """Another process that takes the lock and keeps it until it is killed."""
    process = subprocess.Popen(
        [sys.executable, "-c", _HOLD, str(folder), name], stdout=subprocess.PIPE, text=True
    )
    assert process.stdout is not None and process.stdout.readline().strip() == "held"
    return process


def test_a_second_process_is_refused_naming_the_holders_pid_and_host(tmp_path: Path) -> None:
    holder = _holder_process(tmp_path)
    try:
        with pytest.raises(FolderHeldError, match=f"held by pid {holder.pid} on host ") as error:
            acquire(tmp_path, RUN_LOCK, warn=pytest.fail)
        assert error.value.holder is not None and error.value.holder.pid == holder.pid
        assert f"kill {holder.pid}" in str(error.value)
        assert live_holder(tmp_path, RUN_LOCK) == error.value.holder
    finally:
        holder.kill()
        holder.wait()


def test_the_lock_of_a_killed_holder_is_taken_over_with_a_warning(tmp_path: Path) -> None:
    holder = _holder_process(tmp_path)
    holder.send_signal(signal.SIGKILL)
    holder.wait()
    assert read_holder(tmp_path / RUN_LOCK) is not None  # its file stays behind
    assert live_holder(tmp_path, RUN_LOCK) is None
    warnings: list[str] = []
    lock = acquire(tmp_path, RUN_LOCK, warn=warnings.append)
    try:
        (warning,) = warnings
        assert f"stale lock: pid {holder.pid}" in warning and "ended without letting go" in warning
        recorded = read_holder(tmp_path / RUN_LOCK)
        assert recorded is not None and recorded.pid == os.getpid()
    finally:
        lock.release()


def test_a_holder_that_lets_go_leaves_no_file_and_the_next_takes_it_quietly(
    tmp_path: Path,
) -> None:
    lock = acquire(tmp_path, RUN_LOCK, warn=pytest.fail)
    lock.release()
    lock.release()  # idempotent
    assert not (tmp_path / RUN_LOCK).exists()
    again = acquire(tmp_path, RUN_LOCK, warn=pytest.fail)
    again.release()


def test_looking_at_a_lock_does_not_make_its_acquirer_fail(tmp_path: Path) -> None:
    holder = _holder_process(tmp_path)
    holder.kill()
    holder.wait()
    deadline = time.monotonic() + 2
    while time.monotonic() < deadline:  # a grid looking at the lock while a run takes it
        assert live_holder(tmp_path, RUN_LOCK) is None
        lock = acquire(tmp_path, RUN_LOCK, warn=lambda _: None)
        assert live_holder(tmp_path, RUN_LOCK) is not None
        lock.release()


def test_a_lock_file_planted_as_a_link_is_not_followed(tmp_path: Path) -> None:
    elsewhere = tmp_path / "elsewhere"
    elsewhere.write_text("keep")
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / RUN_LOCK).symlink_to(elsewhere)
    with pytest.raises(OSError):
        acquire(folder, RUN_LOCK, warn=pytest.fail)
    assert elsewhere.read_text() == "keep"
