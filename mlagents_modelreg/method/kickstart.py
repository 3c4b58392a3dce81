"""Keeping a new policy near a teacher's, in pure torch: kickstarting and policy distillation.

Beyond the paper. A run that reuses the source's policy head on a bound encoder starts from a
policy that already acts well; SAC's first updates then follow critics that have seen only
that policy's actions, and in the first 3DBallHard screens they led it away within a few
thousand steps. Kickstarting adds the KL divergence from the teacher (the policy as it was
when full training began) to the new policy, on the batch's observations, with a weight that
falls linearly to 0: the policy may improve on the teacher but not forget it at once.

Policy distillation (Rusu et al. 2016) fits the time-aligned pre-training to what the source's
head does rather than to the latent alone: the source's head, frozen, on the new encoder's
latent of a target observation should act as it does on the source latent of the same step.
A squared-error fit of the latents can leave the directions the head acts along unfitted
(CartPole: greedy actions agreed at chance at a 96% fit of the latents' variance).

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


def softened_q_kl(
    teacher_q: torch.Tensor, student_q: torch.Tensor, temperature: float
) -> torch.Tensor:
    """KL(softmax(teacher_q / T) || softmax(student_q / T)), mean over the batch.

    Rusu et al. 2016's policy distillation of a DQN: a small temperature makes the teacher's
    distribution nearly its greedy action, so the loss goes after the action ranking, not
    the level of the Q-values (which TD learning then sets). The teacher is a fixed target.

    Args:
        teacher_q: (batch, actions), the teacher's Q-values.
        student_q: (batch, actions), the student's.
        temperature: T > 0.

    Returns:
        The scalar divergence (0 when the two rank their actions with equal softened
        margins, in particular when they are equal).
    """
    if temperature <= 0:
        raise ValueError(f"temperature: expected a number > 0, got {temperature!r}")
    if teacher_q.shape != student_q.shape:
        raise ValueError(
            f"student_q: expected the shape of teacher_q {tuple(teacher_q.shape)}, "
            f"got {tuple(student_q.shape)}"
        )
    teacher_log_p = torch.log_softmax(teacher_q.detach() / temperature, dim=-1)
    student_log_p = torch.log_softmax(student_q / temperature, dim=-1)
    return (teacher_log_p.exp() * (teacher_log_p - student_log_p)).sum(dim=-1).mean()
