"""`--torch-device` checked before mlagents-learn starts its environment.

ML-Agents takes any device name: `--torch-device cuda` on a CPU build of torch starts the
environment, then fails on the first tensor with an AssertionError ("Torch not compiled with
CUDA enabled") and a traceback. Checked first, such a device is refused with one line.
"""

from __future__ import annotations

from typing import Optional

import torch
from mlagents.trainers.exception import TrainerConfigError


def check_torch_device(device: Optional[str]) -> None:
    """Refuses a torch device this process cannot use (None: ML-Agents chooses one).

    Raises:
        TrainerConfigError: The name is not a torch device, or it is a CUDA device and this
            torch has no CUDA (a CPU build, or no GPU or driver), or its index is past the
            GPUs there are.
    """
    if device is None:
        return
    try:
        chosen = torch.device(device)
    except (RuntimeError, TypeError) as error:
        raise TrainerConfigError(
            f"--torch-device: expected a torch device such as 'cpu' or 'cuda:0', got {device!r}"
            f" ({error})"
        ) from None
    if chosen.type != "cuda":
        return
    if not torch.cuda.is_available():
        why = "a CPU build" if torch.version.cuda is None else "no usable GPU or driver"
        raise TrainerConfigError(
            f"--torch-device: expected a device this torch can use, got {device!r}: torch"
            f" {torch.__version__} has no CUDA here ({why}); use --torch-device cpu"
        )
    if chosen.index is not None and chosen.index >= torch.cuda.device_count():
        raise TrainerConfigError(
            f"--torch-device: expected one of the {torch.cuda.device_count()} GPU(s) here"
            f" (cuda:0 to cuda:{torch.cuda.device_count() - 1}), got {device!r}"
        )
