"""Checks on what an environment sends, shared by the trainers."""

from __future__ import annotations

import numpy as np
from mlagents.trainers.exception import UnityTrainerException
from mlagents.trainers.trajectory import Trajectory


def check_trajectory_is_finite(trajectory: Trajectory, behavior_name: str) -> None:
    """Refuses NaN or infinite observations and rewards before they reach the buffer.

    Args:
        trajectory: A trajectory from the agent processor.
        behavior_name: The behaviour that produced it, for the message.

    Raises:
        UnityTrainerException: Naming the behaviour, the agent and what is not finite.
    """
    for step_index, step in enumerate(trajectory.steps):
        if not np.isfinite(step.reward):
            raise UnityTrainerException(
                f"behaviour {behavior_name!r}, agent {trajectory.agent_id}: expected finite "
                f"rewards, got {step.reward} at step {step_index} of a trajectory"
            )
        for obs_index, obs in enumerate(step.obs):
            if not np.all(np.isfinite(obs)):
                raise UnityTrainerException(
                    f"behaviour {behavior_name!r}, agent {trajectory.agent_id}: expected finite "
                    f"observations, got non-finite values in observation {obs_index} at step "
                    f"{step_index} of a trajectory"
                )
    for obs_index, obs in enumerate(trajectory.next_obs):
        if not np.all(np.isfinite(obs)):
            raise UnityTrainerException(
                f"behaviour {behavior_name!r}, agent {trajectory.agent_id}: expected finite "
                f"observations, got non-finite values in next observation {obs_index}"
            )
