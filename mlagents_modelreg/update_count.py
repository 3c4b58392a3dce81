"""The number of updates an optimizer has made, kept in its checkpoint.

ML-Agents infers a resumed run's update count from its step, as if updates had started at
step 0; they start at buffer_init_steps, and a run stopped in the middle of a burst of
updates (one per step of a 1000-step trajectory, say) has made fewer than its step implies.
Saved with the checkpoint, the count lets a resumed run make exactly the updates an
uninterrupted one makes (mlagents_modelreg.trainer_mixin).
"""

from __future__ import annotations

from typing import Any

import torch


class UpdateCount(torch.nn.Module):
    """A checkpointable integer: the updates made so far (0 when new)."""

    updates: torch.Tensor

    def __init__(self) -> None:
        super().__init__()
        self.register_buffer("updates", torch.tensor(0, dtype=torch.int64))
        #: Whether the count was loaded from a checkpoint (not so from one written before
        #: the count was saved: then only the step tells how many updates were made).
        self.restored = False

    @property
    def value(self) -> int:
        """The updates made so far."""
        return int(self.updates)

    @value.setter
    def value(self, count: int) -> None:
        self.updates.fill_(count)

    def _load_from_state_dict(
        self, state_dict: dict[str, Any], prefix: str, *args: Any, **kwargs: Any
    ) -> None:
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)
        self.restored = self.restored or f"{prefix}updates" in state_dict
