"""Counts that a resumed run needs and ML-Agents does not checkpoint.

ML-Agents infers a resumed run's update count from its step, as if updates had started at
step 0; they start at buffer_init_steps, and a run stopped in the middle of a burst of
updates (one per step of a 1000-step trajectory, say) has made fewer than its step implies.
DQN's episode count (what spaces its target-network copies with `target_update_unit:
episodes`) is not inferable at all. Saved with the checkpoint, they let a resumed run go on
as an uninterrupted one (mlagents_modelreg.trainers.trainer_mixin).
"""

from __future__ import annotations

import math
from typing import Any

import torch


class SavedCount(torch.nn.Module):
    """A checkpointable integer count (0 when new).

    Attributes:
        restored: Whether the count was loaded from a checkpoint (not so from one written
            before the count was saved).
    """

    count: torch.Tensor

    def __init__(self) -> None:
        super().__init__()
        self.register_buffer("count", torch.tensor(0, dtype=torch.int64))
        self.restored = False

    @property
    def value(self) -> int:
        """The count."""
        return int(self.count)

    @value.setter
    def value(self, count: int) -> None:
        self.count.fill_(count)

    def _load_from_state_dict(
        self, state_dict: dict[str, Any], prefix: str, *args: Any, **kwargs: Any
    ) -> None:
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)
        self.restored = self.restored or f"{prefix}count" in state_dict


def update_steps_at(steps_with_updates: int, steps_per_update: float) -> int:
    """Where ML-Agents' update loop leaves its counter after `steps_with_updates` steps.

    OffPolicyTrainer._update_policy updates while steps / counter > steps_per_update, adding
    1 to the counter (from 1) per update: it stops at the smallest counter >= 1 for which
    that no longer holds, here found with the loop's own float comparison.
    """
    counter = max(1, math.ceil(steps_with_updates / steps_per_update))
    while counter > 1 and steps_with_updates / (counter - 1) <= steps_per_update:
        counter -= 1
    while steps_with_updates / counter > steps_per_update:
        counter += 1
    return counter
