"""Kickstarting's math alone: the Gaussian KL and the weight's schedule."""

from __future__ import annotations

import pytest
import torch

from mlagents_modelreg.method.kickstart import gaussian_kl, kickstart_weight_at


def test_the_divergence_of_a_policy_from_itself_is_zero() -> None:
    mean, std = torch.randn(32, 2), torch.rand(32, 2) + 0.1
    assert gaussian_kl(mean, std, mean, std).item() == pytest.approx(0.0, abs=1e-6)


def test_the_divergence_matches_torch_distributions() -> None:
    teacher = torch.distributions.Normal(torch.randn(16, 3), torch.rand(16, 3) + 0.2)
    student = torch.distributions.Normal(torch.randn(16, 3), torch.rand(16, 3) + 0.2)
    expected = torch.distributions.kl_divergence(teacher, student).sum(-1).mean()
    got = gaussian_kl(teacher.mean, teacher.stddev, student.mean, student.stddev)
    assert got.item() == pytest.approx(expected.item(), rel=1e-5)


def test_only_the_student_gets_gradients() -> None:
    teacher_mean = torch.randn(8, 2, requires_grad=True)
    student_mean = torch.randn(8, 2, requires_grad=True)
    std = torch.ones(8, 2)
    gaussian_kl(teacher_mean, std, student_mean, std).backward()
    assert teacher_mean.grad is None
    assert student_mean.grad is not None and student_mean.grad.abs().sum() > 0


def test_the_weight_falls_linearly_to_zero() -> None:
    assert kickstart_weight_at(0, 2.0, 100) == 2.0
    assert kickstart_weight_at(50, 2.0, 100) == 1.0
    assert kickstart_weight_at(150, 2.0, 100) == 0.0
    assert kickstart_weight_at(10, 0.0, 100) == 0.0
    assert kickstart_weight_at(10, 2.0, 0) == 0.0
