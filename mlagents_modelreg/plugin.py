"""Entry point of the `mlagents.trainer_type` plugin group."""

from __future__ import annotations

import os
import sys
from typing import Any


def get_trainer_types() -> tuple[dict[str, Any], dict[str, Any]]:
    """Registers the trainer types of this package with mlagents-learn.

    Also records this interpreter in MLAGENTS_MODELREG_PYTHON, so that the environment
    launchers in envs/, which mlagents-learn starts as child processes, run on the same
    Python and packages.

    Returns:
        ({trainer name: trainer class}, {trainer name: settings class}).
    """
    from mlagents_modelreg.sac.trainer import TRAINER_NAME as SAC_NAME
    from mlagents_modelreg.sac.trainer import SACModelRegTrainer
    from mlagents_modelreg.settings import SACModelRegSettings

    os.environ.setdefault("MLAGENTS_MODELREG_PYTHON", sys.executable)
    return {SAC_NAME: SACModelRegTrainer}, {SAC_NAME: SACModelRegSettings}
