"""children: a grid's mlagents-learn processes die with it and save when it is stopped."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from mlagents_learn_helpers import wait_for

#: A stand-in for mlagents-learn: asks for the parent-death signal as the plugin does, saves
#: (writes its file) on SIGTERM.
_CHILD = textwrap.dedent(
    """
    import signal, sys, time
    from pathlib import Path
    from mlagents_modelreg.runtime import children
    def save(signum, frame):
        Path(sys.argv[1]).write_text("saved")
        sys.exit(0)
    signal.signal(signal.SIGTERM, save)
    children.die_with_parent()
    Path(sys.argv[1] + ".started").write_text("")
    time.sleep(600)
    """
)

#: A stand-in grid: starts the child through children.start and waits for it.
_PARENT = textwrap.dedent(
    """
    import sys
    from mlagents_modelreg.runtime import children
    child = children.start([sys.executable, "-c", sys.argv[1], sys.argv[2]])
    print(child.pid, flush=True)
    child.wait()
    """
)


def _start_grid(saved: Path) -> tuple[subprocess.Popen, int]:
    grid = subprocess.Popen(
        [sys.executable, "-c", _PARENT, _CHILD, str(saved)], stdout=subprocess.PIPE, text=True
    )
    assert grid.stdout is not None
    child = int(grid.stdout.readline())
    assert wait_for(Path(f"{saved}.started").exists, 60)
    return grid, child


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as stat:  # a zombie has ended
        return stat.read().split(")")[-1].split()[0] != "Z"


def test_a_child_saves_and_ends_when_its_grid_is_killed(tmp_path: Path) -> None:
    saved = tmp_path / "saved"
    grid, child = _start_grid(saved)
    grid.send_signal(signal.SIGKILL)
    grid.wait()
    assert wait_for(lambda: not _alive(child), 30)
    assert saved.read_text() == "saved"


def test_a_child_runs_in_its_own_process_group(tmp_path: Path) -> None:
    """A terminal's Ctrl-C reaches the grid only, which passes it on as SIGTERM."""
    grid, child = _start_grid(tmp_path / "saved")
    try:
        assert os.getpgid(child) != os.getpgid(grid.pid)
    finally:
        grid.kill()
        grid.wait()
        wait_for(lambda: not _alive(child), 30)


def test_a_child_whose_grid_died_before_it_started_does_not_train() -> None:
    script = (
        "from mlagents_modelreg.runtime import children; children.die_with_parent(); print('ran')"
    )
    completed = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        env=dict(os.environ, MLAGENTS_MODELREG_PARENT_PID="1"),  # not its parent
        timeout=60,
    )
    assert completed.returncode == 1
    assert "pid 1) has ended: not training" in completed.stderr
    assert "ran" not in completed.stdout


def test_stop_signals_each_live_child_once_and_starts_no_other(tmp_path: Path) -> None:
    from mlagents_modelreg.runtime import children

    saved = tmp_path / "saved"
    try:
        child = children.start([sys.executable, "-c", _CHILD, str(saved)])
        assert wait_for(Path(f"{saved}.started").exists, 60)
        assert children.stop("SIGTERM") is True
        assert children.stop("SIGTERM") is False
        assert child.wait(timeout=30) == 0
        assert saved.read_text() == "saved"
        started = time.monotonic()
        try:
            children.start([sys.executable, "-c", "pass"])
            raise AssertionError("started after the stop")
        except children.StopRequestedError:
            assert time.monotonic() - started < 5
        children.forget(child)
    finally:
        children.reset()
