"""How many threads torch uses in a trainer process, when the user says so.

ML-Agents sets torch's thread count when it is imported: half the machine's cores, between
1 and 4 (`mlagents.torch_utils.cpu_utils`). On the 2-core machines this project trains on
that is one thread, right for two trainings at a time and possibly slow for one alone.
``MLAGENTS_MODELREG_TORCH_THREADS=N`` sets N instead when a trainer of this package is
created. The setting is the process's: in a run with a sac_modelreg or dqn_modelreg
behaviour it holds for every behaviour's inference and updates, stock trainers' too; a run
with stock trainers only is left alone. Unset or empty, ML-Agents' choice stands. More
threads change the order of floating-point sums in the CPU kernels, so a run is then not bit
for bit the run it would have been on one thread (as across machines), only the same
algorithm; the count is logged. A bad value is refused when a config with such a behaviour
is parsed (ModelRegFields), before the environment starts.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Optional

import torch
from mlagents.trainers.exception import TrainerConfigError
from mlagents_envs.logging_util import get_logger

TORCH_THREADS_VARIABLE = "MLAGENTS_MODELREG_TORCH_THREADS"
logger = get_logger(__name__)


def torch_threads(environment: Optional[Mapping[str, str]] = None) -> Optional[int]:
    """The thread count the variable asks for.

    Args:
        environment: The variables to read; ``os.environ`` by default.

    Returns:
        The count, or None when the variable is unset or empty.

    Raises:
        TrainerConfigError: The variable is not a positive integer.
    """
    text = (os.environ if environment is None else environment).get(TORCH_THREADS_VARIABLE)
    if text is None or not text.strip():
        return None
    try:
        count = int(text)
    except ValueError:
        count = 0
    if count < 1:
        raise TrainerConfigError(
            f"{TORCH_THREADS_VARIABLE}: expected a positive integer (torch threads per "
            f"trainer process), got {text!r}"
        )
    return count


def apply_torch_threads(environment: Optional[Mapping[str, str]] = None) -> int:
    """Sets torch's thread count from the variable, if set.

    Args:
        environment: The variables to read; ``os.environ`` by default.

    Returns:
        The thread count torch uses now.

    Raises:
        TrainerConfigError: The variable is not a positive integer.
    """
    count = torch_threads(environment)
    if count is not None and count != torch.get_num_threads():
        torch.set_num_threads(count)
        logger.info(f"torch threads: {count} (from {TORCH_THREADS_VARIABLE})")
    return torch.get_num_threads()
