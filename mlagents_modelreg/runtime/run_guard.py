"""mlagents-learn's run folder: inside --results-dir, and trained by one process at a time.

ML-Agents joins `--results-dir` and `--run-id` as they come: `--run-id=../x` or an absolute
path trains outside the results folder without a word. And nothing stops two mlagents-learn
processes on one run (two `--resume` of the same run id): both train, both exit 0, and one's
checkpoints, episodes and curves silently replace the other's.

Installed by the plugin in mlagents-learn, before it touches the run folder:
- `run_training` refuses a run id that is absolute or climbs out with `..`, and a
  `--torch-device` this torch cannot use (mlagents_modelreg.runtime.torch_device), before anything;
- `validate_existing_directories` (the check ML-Agents makes first, by the name learn.py
  looks up) also takes the run folder's lock (mlagents_modelreg.runtime.folder_lock) and holds it
  until the process ends. A second process on the run is refused there, before anything is
  written, naming the holder; a lock left by a killed process is taken over with a warning.
"""

from __future__ import annotations

import atexit
import os
import sys
from collections.abc import Callable
from pathlib import Path, PurePath
from types import ModuleType
from typing import Any, Optional

from mlagents.trainers import learn
from mlagents.trainers.exception import UnityTrainerException
from mlagents_envs.logging_util import get_logger

from mlagents_modelreg.runtime.folder_lock import RUN_LOCK, FolderHeldError, FolderLock, acquire
from mlagents_modelreg.runtime.torch_device import check_torch_device

logger = get_logger(__name__)

_held: Optional[FolderLock] = None
_installed = False


def check_run_id(run_id: str) -> None:
    """Refuses a run id whose folder would not be inside --results-dir.

    Raises:
        UnityTrainerException: The run id is empty, absolute, or has a `..` part.
    """
    parts = PurePath(run_id).parts
    if not run_id or PurePath(run_id).is_absolute() or ".." in parts or not parts:
        raise UnityTrainerException(
            "--run-id: expected a name inside --results-dir (no leading '/', no '..'), got "
            f"{run_id!r}"
        )


def hold_run_folder(write_path: str) -> FolderLock:
    """Takes the lock of the run folder `write_path` for the rest of this process's life.

    Args:
        write_path: The run folder (created if missing).

    Returns:
        The held lock (let go at exit).

    Raises:
        UnityTrainerException: Another live process holds the run, or the folder cannot be
            made or written (--results-dir is a file, or not writable).
    """
    global _held
    if _held is not None and _held.held:
        return _held
    folder = Path(write_path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        lock = acquire(folder, RUN_LOCK, warn=logger.warning)
    except FolderHeldError as error:
        raise UnityTrainerException(
            f"run folder: {error}; two processes training one run replace each other's work"
        ) from None
    except OSError as error:  # --results-dir is a file, or not writable
        raise UnityTrainerException(
            f"--results-dir: expected a folder this user can write the run folder {folder} in,"
            f" got {error.strerror or error} ({error.filename or folder})"
        ) from None
    atexit.register(lock.release)
    _held = lock
    return lock


def _validating_and_holding(original: Callable[..., None]) -> Callable[..., None]:
    def validate_existing_directories(
        output_path: str, resume: bool, force: bool, init_path: Optional[str] = None
    ) -> None:
        if os.path.isdir(output_path):  # held elsewhere: say that, not "previous data found"
            hold_run_folder(output_path)
        original(output_path, resume, force, init_path)
        hold_run_folder(output_path)

    return validate_existing_directories


def _checking_run_id(original: Callable[..., None]) -> Callable[..., None]:
    def run_training(run_seed: int, options: Any, num_areas: int) -> None:
        check_run_id(options.checkpoint_settings.run_id)
        check_torch_device(options.torch_settings.device)
        original(run_seed, options, num_areas)

    return run_training


def learn_modules() -> list[ModuleType]:
    """mlagents.trainers.learn, and `__main__` too when it is learn.py (`python -m ...learn`).

    Under `-m` the module that runs is `__main__`, a second copy of learn.py: its functions
    look up `run_training` and `validate_existing_directories` in its own globals.
    """
    modules = [learn]
    main = sys.modules.get("__main__")
    main_file = os.path.normpath(str(getattr(main, "__file__", "")))
    if main is not None and main_file.endswith(os.path.join("mlagents", "trainers", "learn.py")):
        modules.append(main)
    return modules


def install() -> None:
    """Wraps the two functions where learn.py looks them up, once (in mlagents-learn only)."""
    global _installed
    if _installed:
        return
    for module in learn_modules():
        module.validate_existing_directories = _validating_and_holding(  # type: ignore[attr-defined]
            module.validate_existing_directories  # type: ignore[attr-defined]
        )
        module.run_training = _checking_run_id(module.run_training)  # type: ignore[attr-defined]
    _installed = True
