"""SIGTERM handled as Ctrl-C inside mlagents-learn, and workers that die with the trainer.

`timeout`, Slurm, Kubernetes and systemd stop a job with SIGTERM, whose default action kills
mlagents-learn at once: nothing is saved. mlagents-learn saves the checkpoint and ONNX on
KeyboardInterrupt (Ctrl-C), so SIGTERM is turned into KeyboardInterrupt; its workers inherit
the handler through fork, as they get SIGINT from a terminal's Ctrl-C. A second SIGTERM
while the first is being handled is ignored, so that the save it started can finish.

ML-Agents' environment workers are child processes that outlive a SIGKILLed trainer and keep
its port. Each worker forked by the trainer asks Linux for SIGTERM when its parent dies
(PR_SET_PDEATHSIG), which closes its environment as Ctrl-C does. An mlagents-learn started by
`mlagents-modelreg experiment` asks the same for itself, so that it saves and ends when the
grid dies (mlagents_modelreg.runtime.children).
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
from types import FrameType
from typing import Optional

from mlagents_envs.logging_util import get_logger

from mlagents_modelreg.runtime import children

logger = get_logger(__name__)

_PR_SET_PDEATHSIG = 1
_installed = False


def _sigterm_as_interrupt(signum: int, frame: Optional[FrameType]) -> None:
    signal.signal(signal.SIGTERM, _ignore_repeated)
    raise KeyboardInterrupt(f"signal {signum} (SIGTERM)")


def _ignore_repeated(signum: int, frame: Optional[FrameType]) -> None:
    logger.warning("SIGTERM again: still saving, please wait (SIGKILL stops without saving)")


def _restore_in_child() -> None:
    signal.signal(signal.SIGTERM, _sigterm_as_interrupt)


def _die_with_parent() -> None:
    """In a forked child: SIGTERM when the process that forked it dies (Linux only)."""
    _restore_in_child()
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: the worker may outlive a killed trainer
        return


def is_mlagents_learn(argv0: str) -> bool:
    """Whether this process is mlagents-learn (the console script or `-m ...learn`)."""
    path = os.path.normpath(argv0)
    return os.path.basename(path) == "mlagents-learn" or path.endswith(
        os.path.join("mlagents", "trainers", "learn.py")
    )


def install() -> bool:
    """Installs the handlers in mlagents-learn, once; a no-op where it cannot or should not.

    Only mlagents-learn gets them (not a program that merely loads the plugins, such as a
    test runner), only the main thread may set signal handlers, and a SIGTERM handler
    someone else set is kept.

    Returns:
        Whether the handlers are installed (now or before).
    """
    global _installed
    if _installed:
        return True
    if not is_mlagents_learn(sys.argv[0]):
        return False
    if threading.current_thread() is not threading.main_thread():
        return False
    if signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        return False
    signal.signal(signal.SIGTERM, _sigterm_as_interrupt)
    if sys.platform.startswith("linux"):
        os.register_at_fork(after_in_child=_die_with_parent)
    children.die_with_parent()
    _installed = True
    return True
