"""The mlagents-learn processes a grid starts: they die with it and stop with it, saved.

`mlagents-modelreg experiment` starts each run as a child mlagents-learn. Killed (SIGKILL, an
out-of-memory kill) it used to leave them training, parented to init; stopped with SIGTERM
it died at once, with the same result; Ctrl-C printed a traceback. Here:
- each child runs in its own process group (a terminal's Ctrl-C reaches the grid only, which
  passes it on) and asks Linux for SIGTERM when the grid dies (PR_SET_PDEATHSIG, set by the
  child itself when the plugin loads: :func:`die_with_parent`); mlagents-learn, with this
  package's plugin, saves on SIGTERM as on Ctrl-C;
- :func:`stop` sends every live child SIGTERM once and starts no child after it; the grid
  waits for them to save (:class:`RunsStoppedError` carries what they left).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from types import FrameType
from typing import Any, Optional

#: The pid of the grid that started an mlagents-learn; the child dies with that process.
PARENT_VARIABLE = "MLAGENTS_MODELREG_PARENT_PID"
_PR_SET_PDEATHSIG = 1

_lock = threading.RLock()  # re-entrant: the signal handler may run while the main thread holds it
_live: dict[int, subprocess.Popen] = {}
_stopped_by: Optional[str] = None


class StopRequestedError(Exception):
    """A child was about to start after :func:`stop`; it was not started."""


class RunsStoppedError(Exception):
    """The runs were stopped by a signal; the started ones saved (or tried to) and ended.

    Attributes:
        reason: What stopped them ("SIGTERM", "SIGINT (Ctrl-C)").
        results: The results of the runs that were running when the stop came
            (mlagents_modelreg.research.runs.RunResult).
    """

    def __init__(self, reason: str, results: Sequence[Any]) -> None:
        """Records the reason and the interrupted runs' results."""
        super().__init__(f"stopped by {reason}")
        self.reason = reason
        self.results = list(results)


def start(command: list[str], **popen_arguments: Any) -> subprocess.Popen:
    """Starts `command` as a child that dies with this process and stops with :func:`stop`.

    Args:
        command: The command line.
        **popen_arguments: Further arguments of subprocess.Popen (`env` is extended with
            :data:`PARENT_VARIABLE`).

    Returns:
        The started process, registered until :func:`forget`.

    Raises:
        StopRequestedError: :func:`stop` was called: nothing is started.
    """
    environment = dict(popen_arguments.pop("env", None) or os.environ)
    environment[PARENT_VARIABLE] = str(os.getpid())
    with _lock:
        if _stopped_by is not None:
            raise StopRequestedError(f"not started: stopped by {_stopped_by}")
        process = subprocess.Popen(
            command, env=environment, start_new_session=True, **popen_arguments
        )
        _live[process.pid] = process
    return process


def forget(process: subprocess.Popen) -> None:
    """Takes an ended (or abandoned) child off the list that :func:`stop` signals."""
    with _lock:
        _live.pop(process.pid, None)


def stop(reason: str) -> bool:
    """Sends each live child SIGTERM (they save and exit) and starts no child after this.

    Returns:
        Whether this was the first stop (a second one sends nothing).
    """
    global _stopped_by
    with _lock:
        if _stopped_by is not None:
            return False
        _stopped_by = reason
        for process in list(_live.values()):
            if process.poll() is None:
                try:
                    process.send_signal(signal.SIGTERM)
                except ProcessLookupError:
                    continue
    return True


def stopped_by() -> Optional[str]:
    """What stopped this process's runs (None: no stop yet)."""
    return _stopped_by


def reset() -> None:
    """Forgets an earlier stop (for a process that runs grids again, such as a test)."""
    global _stopped_by
    with _lock:
        _stopped_by = None


_SIGNAL_NAMES = {signal.SIGINT: "SIGINT (Ctrl-C)", signal.SIGTERM: "SIGTERM"}


@contextlib.contextmanager
def stop_handlers(print_line: Callable[[str], None]) -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM stop the runs (:func:`stop`), not this process.

    The first signal asks every run to save and end; a second one says that they are saving.
    The handlers that were set before come back at the block's end, and the stop is
    forgotten (:func:`reset`). Use from the main thread.
    """

    def handle(signum: int, frame: Optional[FrameType]) -> None:
        reason = _SIGNAL_NAMES.get(signal.Signals(signum), signal.Signals(signum).name)
        if stop(reason):
            print_line(f"{reason}: stopping; each running run saves its checkpoint first")
        else:
            print_line(
                f"{reason} again: the runs are still saving, please wait (SIGKILL of this "
                "process stops them too, after they saved)"
            )

    previous = {signum: signal.signal(signum, handle) for signum in _SIGNAL_NAMES}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        reset()


def die_with_parent() -> None:
    """In an mlagents-learn started by :func:`start`: SIGTERM when the grid that started it dies.

    Linux sends the signal when the thread that started the process ends; the grid's thread
    waits for its child until it ends. If the grid died before this runs, the process exits at
    once with status 1 (it has trained nothing yet). A no-op outside Linux or without
    :data:`PARENT_VARIABLE`, which is removed so that the child's own children do not read it.
    """
    parent = os.environ.pop(PARENT_VARIABLE, None)
    if parent is None or not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    except (OSError, AttributeError):
        return
    if str(os.getppid()) != parent:
        # Not SystemExit: mlagents-learn catches every exception of a plugin's set-up.
        print(
            f"mlagents-learn: the process that started it (pid {parent}) has ended: not training",
            file=sys.stderr,
            flush=True,
        )
        os._exit(1)
