"""Fixtures shared by several test modules."""

from __future__ import annotations

import os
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


@pytest.fixture(autouse=True, scope="session")
def _kernel_choice_outside_the_home(tmp_path_factory: pytest.TempPathFactory) -> None:
    """The fast update path keeps its timed kernel choice in a folder of the test session.

    Not in the user's ~/.cache (linear_kernels.KERNEL_CACHE_VARIABLE); set in os.environ so
    that the mlagents-learn processes of the end-to-end tests inherit it.
    """
    variable = "MLAGENTS_MODELREG_CACHE_DIR"
    if not os.environ.get(variable):
        os.environ[variable] = str(tmp_path_factory.mktemp("kernel-cache"))
