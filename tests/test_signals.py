"""Which processes get the SIGTERM handler."""

from __future__ import annotations

import signal

from mlagents_modelreg import signals


def test_only_mlagents_learn_is_recognised() -> None:
    assert signals.is_mlagents_learn("/x/.venv/bin/mlagents-learn")
    assert signals.is_mlagents_learn("/x/site-packages/mlagents/trainers/learn.py")
    assert not signals.is_mlagents_learn("/x/.venv/bin/pytest")


def test_a_program_that_only_loads_the_plugin_keeps_its_sigterm() -> None:
    assert signals.install() is False
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
