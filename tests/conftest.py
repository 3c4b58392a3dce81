"""Fixtures shared by several test modules."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture
def run_in_tmp_path(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Runs the test in its tmp_path.

    MuJoCo appends warnings (HalfCheetah-v5's model: a deprecation) to ./MUJOCO_LOG.TXT, which
    would otherwise land in the checkout.
    """
    monkeypatch.chdir(tmp_path)
    return tmp_path
