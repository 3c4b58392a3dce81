"""Kickstarting (Schmitt et al. 2018), in pure torch: keep a new policy near a teacher at first.

Beyond the paper. A run that reuses the source's policy head on a bound encoder starts from a
policy that already acts well; SAC's first updates then follow critics that have seen only
that policy's actions, and in the first 3DBallHard screens they led it away within a few
thousand steps. Kickstarting adds the KL divergence from the teacher (the policy as it was
when full training began) to the new policy, on the batch's observations, with a weight that
falls linearly to 0: the policy may improve on the teacher but not forget it at once.

No ML-Agents import: the SAC optimizer and the tests use it as is.
"""

from __future__ import annotations

import torch


def gaussian_kl(
    teacher_mean: torch.Tensor,
    teacher_std: torch.Tensor,
    student_mean: torch.Tensor,
    student_std: torch.Tensor,
) -> torch.Tensor:
    """KL(teacher || student) of diagonal Gaussians, summed over actions, mean over the batch.

    Both are the distributions before tanh squashing (the squash is the same invertible map
    for both, so it leaves the divergence unchanged). The teacher is a fixed target.

    Args:
        teacher_mean: (batch, actions).
        teacher_std: (batch, actions) or broadcastable to it.
        student_mean: (batch, actions).
        student_std: (batch, actions) or broadcastable to it.

    Returns:
        The scalar divergence (0 when the two are equal).
    """
    teacher_mean, teacher_std = teacher_mean.detach(), teacher_std.detach()
    teacher_var, student_var = teacher_std.pow(2), student_std.pow(2)
    per_action = (
        torch.log(student_std / teacher_std)
        + (teacher_var + (teacher_mean - student_mean).pow(2)) / (2.0 * student_var)
        - 0.5
    )
    return per_action.sum(dim=-1).mean()


def kickstart_weight_at(steps_into_training: float, weight: float, steps: int) -> float:
    """The kickstarting weight: `weight` at the start of full training, 0 after `steps` steps.

    Args:
        steps_into_training: Steps since full training began (after the warm-ups).
        weight: The starting weight.
        steps: Steps over which it falls linearly to 0.

    Returns:
        The weight; 0 when `weight` or `steps` is 0.
    """
    if weight <= 0 or steps <= 0:
        return 0.0
    return weight * max(0.0, 1.0 - steps_into_training / steps)
