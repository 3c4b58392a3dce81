"""The mmap threshold is fixed on Linux, and a user's own setting is left alone.

Its effect on a run's memory is measured by benchmarks/replay_memory.py (see
benchmarks/RESULTS.md), not here: it depends on the allocation history of a whole run.
"""

from __future__ import annotations

import sys

import pytest

from mlagents_modelreg.allocator import fix_mmap_threshold


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_the_threshold_is_set_unless_the_user_set_it(monkeypatch) -> None:
    assert fix_mmap_threshold() is True
    monkeypatch.setenv("MALLOC_MMAP_THRESHOLD_", "65536")
    assert fix_mmap_threshold() is False
