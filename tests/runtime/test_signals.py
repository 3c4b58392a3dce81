"""Which processes get the SIGTERM handler."""

from __future__ import annotations

import signal
import subprocess
import sys

from mlagents_modelreg.runtime import signals


def test_only_mlagents_learn_is_recognised() -> None:
    assert signals.is_mlagents_learn("/x/.venv/bin/mlagents-learn")
    assert signals.is_mlagents_learn("/x/site-packages/mlagents/trainers/learn.py")
    assert not signals.is_mlagents_learn("/x/.venv/bin/pytest")


def test_a_program_that_only_loads_the_plugin_keeps_its_sigterm() -> None:
    assert signals.install() is False
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_sigterm_interrupts_and_a_second_one_while_saving_is_ignored() -> None:
    # A process of its own: the handlers are set for real and real signals are sent.
    script = """
import os, signal
from mlagents_modelreg.runtime import signals
signal.signal(signal.SIGTERM, signals._sigterm_as_interrupt)
try:
    os.kill(os.getpid(), signal.SIGTERM)
    signal.pause()
except KeyboardInterrupt as interrupt:
    print("interrupted:", interrupt)
    os.kill(os.getpid(), signal.SIGTERM)  # again, while 'saving'
    print("saved")
"""
    completed = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=60
    )
    assert completed.returncode == 0, completed.stderr
    lines = completed.stdout.splitlines()  # ML-Agents' logger writes to stdout
    assert lines[0] == "interrupted: signal 15 (SIGTERM)"
    assert "SIGTERM again: still saving" in lines[1]
    assert lines[2:] == ["saved"]
