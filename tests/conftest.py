"""Fixtures shared by several test modules."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

# Some test modules use helpers of a module in another tests folder (test_folder_lock's
# holder process, test_experiment's grid): every tests folder is importable, whichever subset
# of the suite runs (pytest itself puts a folder on sys.path only when it collects from it).
for _folder in sorted(Path(__file__).resolve().parent.iterdir()):
    if _folder.is_dir() and _folder.name.isidentifier() and str(_folder) not in sys.path:
        sys.path.append(str(_folder))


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
